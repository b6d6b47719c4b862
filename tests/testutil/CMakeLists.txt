# Test helpers shared by every test executable (temp folders, error capture).
add_library(ibrflow_testutil INTERFACE)
target_include_directories(ibrflow_testutil INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_testutil INTERFACE ibrflow::core GTest::gtest GTest::gtest_main)
