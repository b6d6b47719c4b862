add_executable(ibrflow_view_tests camera_path_test.cpp)
target_link_libraries(ibrflow_view_tests PRIVATE ibrflow::view ibrflow_testutil Eigen3::Eigen)
gtest_discover_tests(ibrflow_view_tests TEST_PREFIX "view." DISCOVERY_TIMEOUT 30)
