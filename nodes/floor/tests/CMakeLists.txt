add_executable(ibrflow_floor_tests floor_test.cpp)
target_link_libraries(ibrflow_floor_tests PRIVATE ibrflow_floor ibrflow_scene_synthetic ibrflow_segment_slic
  ibrflow_depth_samples ibrflow_testutil)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_floor_tests TEST_PREFIX "floor." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
