add_executable(ibrflow_depth_learn_tests refiner_test.cpp node_test.cpp)
target_include_directories(ibrflow_depth_learn_tests PRIVATE ../../depth_errors/tests)
target_link_libraries(ibrflow_depth_learn_tests PRIVATE ibrflow_depth_learn ibrflow_depth_errors ibrflow_feature_daisy
  ibrflow_scene_synthetic ibrflow_segment_slic ibrflow_depth_samples ibrflow_depth_synthesis ibrflow_planes
  ibrflow_testutil)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_depth_learn_tests TEST_PREFIX "depth_learn." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
