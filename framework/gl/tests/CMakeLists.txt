add_executable(ibrflow_gl_tests gl_timer_test.cpp)
target_link_libraries(ibrflow_gl_tests PRIVATE ibrflow::gl GTest::gtest_main)
# Alone: timings on llvmpipe share the CPU cores with whatever runs beside.
gtest_discover_tests(ibrflow_gl_tests TEST_PREFIX "gl." DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 120)
