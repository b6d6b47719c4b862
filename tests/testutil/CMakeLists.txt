# Test helpers and fixtures shared by the test executables (temp folders,
# error capture, graphs through the executor, constructed scenes and
# segmentations). Headers only: a fixture that names a node family's types
# is used by tests that link that family.
add_library(ibrflow_testutil INTERFACE)
target_include_directories(ibrflow_testutil INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_testutil INTERFACE ibrflow::core GTest::gtest GTest::gtest_main)
