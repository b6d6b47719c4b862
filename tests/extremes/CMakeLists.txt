# Stability at the extremes: degenerate and extreme inputs through
# the real nodes. ctest -L extremes.
add_executable(ibrflow_extremes_tests cars2_test.cpp chain_test.cpp import_test.cpp objects_test.cpp size_test.cpp)
target_link_libraries(ibrflow_extremes_tests PRIVATE ibrflow_segment_slic
  ibrflow_depth_samples ibrflow_depth_synthesis ibrflow_planes
  ibrflow_select_bayes ibrflow_render_ibr ibrflow_eval ibrflow_scene_synthetic
  ibrflow_scene_import ibrflow_image ibrflow_scene_assets ibrflow_cad_database ibrflow_detect_cars
  ibrflow_detect_multiview ibrflow_cad_retrieve ibrflow_pose_initial ibrflow_pose_align ibrflow_mesh_morph ibrflow_testutil GTest::gmock opencv_imgcodecs)
gtest_discover_tests(ibrflow_extremes_tests TEST_PREFIX "extremes." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS extremes TIMEOUT 60)
