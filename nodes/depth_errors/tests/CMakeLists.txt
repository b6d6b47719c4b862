add_executable(ibrflow_depth_errors_tests errors_test.cpp evaluate_test.cpp expansion_test.cpp node_test.cpp
  plane_depth_test.cpp chunked_test.cpp)
target_link_libraries(ibrflow_depth_errors_tests PRIVATE ibrflow_depth_errors ibrflow_scene_synthetic
  ibrflow_segment_slic ibrflow_depth_samples ibrflow_depth_synthesis ibrflow_planes ibrflow_testutil)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_depth_errors_tests TEST_PREFIX "depth_errors." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
