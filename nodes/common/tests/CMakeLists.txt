# Test helpers shared with the other node families' tests (temp folders).
add_library(ibrflow_testutil INTERFACE)
target_include_directories(ibrflow_testutil INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_testutil INTERFACE ibrflow::core GTest::gtest GTest::gtest_main)

add_executable(ibrflow_data_tests image_set_test.cpp metrics_test.cpp)
target_link_libraries(ibrflow_data_tests PRIVATE ibrflow::data ibrflow_testutil opencv_imgcodecs)
gtest_discover_tests(ibrflow_data_tests TEST_PREFIX "data." DISCOVERY_TIMEOUT 30)
