add_executable(ibrflow_warp_tests source_view_test.cpp swarp_test.cpp map_test.cpp)
target_link_libraries(ibrflow_warp_tests PRIVATE ibrflow_warp ibrflow_testutil TBB::tbb)
gtest_discover_tests(ibrflow_warp_tests TEST_PREFIX "warp." DISCOVERY_TIMEOUT 30)
