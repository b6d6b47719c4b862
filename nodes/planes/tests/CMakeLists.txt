add_executable(ibrflow_planes_tests nodes_test.cpp plane_fit_test.cpp)
target_link_libraries(ibrflow_planes_tests PRIVATE ibrflow_planes ibrflow_testutil TBB::tbb)
gtest_discover_tests(ibrflow_planes_tests TEST_PREFIX "planes." DISCOVERY_TIMEOUT 30)
