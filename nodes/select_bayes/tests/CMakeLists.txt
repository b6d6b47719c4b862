add_executable(ibrflow_select_bayes_tests bayes_test.cpp likelihood_test.cpp nodes_test.cpp)
target_link_libraries(ibrflow_select_bayes_tests PRIVATE ibrflow_select_bayes
  ibrflow_scene_synthetic ibrflow_segment_slic ibrflow_depth_samples ibrflow_planes
  ibrflow_testutil opencv_imgcodecs TBB::tbb)
# The synthetic chain renders on llvmpipe in CI: give discovery and the tests room.
gtest_discover_tests(ibrflow_select_bayes_tests TEST_PREFIX "select_bayes." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
