add_executable(ibrflow_data_tests image_set_test.cpp labels_renders_test.cpp metrics_test.cpp scene_test.cpp
  mesh_refs_test.cpp stats_test.cpp superpixels_test.cpp truth_test.cpp features_test.cpp)
target_link_libraries(ibrflow_data_tests PRIVATE ibrflow::data ibrflow_testutil opencv_imgcodecs)
gtest_discover_tests(ibrflow_data_tests TEST_PREFIX "data." DISCOVERY_TIMEOUT 30)
