add_executable(ibrflow_render_ibr_tests renderer_test.cpp nodes_test.cpp patches_test.cpp)
target_link_libraries(ibrflow_render_ibr_tests PRIVATE ibrflow_render_ibr ibrflow_scene_synthetic
  ibrflow_segment_slic ibrflow_depth_samples ibrflow_depth_synthesis
  ibrflow_planes ibrflow_testutil ibrflow::view opencv_imgcodecs TBB::tbb)
gtest_discover_tests(ibrflow_render_ibr_tests TEST_PREFIX "render_ibr." DISCOVERY_TIMEOUT 60)

# `ibrflow view` on the render nodes' view, through the real CLI and plugins,
# in a window under xvfb-run.
add_executable(ibrflow_view_command_tests view_command_test.cpp)
target_link_libraries(ibrflow_view_command_tests PRIVATE ibrflow_testutil opencv_core opencv_imgcodecs)
target_compile_definitions(ibrflow_view_command_tests PRIVATE
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>"
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ibrflow_view_command_tests ibrflow ibrflow_plugins)
gtest_discover_tests(ibrflow_view_command_tests TEST_PREFIX "viewer." PROPERTIES TIMEOUT 300
  DISCOVERY_TIMEOUT 30)
