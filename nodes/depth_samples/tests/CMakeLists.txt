add_executable(ibrflow_depth_samples_tests depth_samples_test.cpp nodes_test.cpp)
target_link_libraries(ibrflow_depth_samples_tests PRIVATE ibrflow_depth_samples
  ibrflow_testutil)
gtest_discover_tests(ibrflow_depth_samples_tests TEST_PREFIX "depth_samples." DISCOVERY_TIMEOUT 30)
# scene_source.h: the test-only scene node shared with segment_slic's tests.
