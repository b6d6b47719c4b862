add_executable(ibrflow_viewer_tests fly_camera_test.cpp)
target_link_libraries(ibrflow_viewer_tests PRIVATE ibrflow_viewer GTest::gtest_main)
gtest_discover_tests(ibrflow_viewer_tests TEST_PREFIX "viewer." DISCOVERY_TIMEOUT 30)

# The command through the real CLI and plugins, in a window under xvfb-run.
add_executable(ibrflow_view_command_tests view_command_test.cpp)
target_link_libraries(ibrflow_view_command_tests PRIVATE ibrflow_testutil opencv_core opencv_imgcodecs)
target_compile_definitions(ibrflow_view_command_tests PRIVATE
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>"
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ibrflow_view_command_tests ibrflow ibrflow_plugins)
gtest_discover_tests(ibrflow_view_command_tests TEST_PREFIX "viewer." PROPERTIES TIMEOUT 300
  DISCOVERY_TIMEOUT 30)
