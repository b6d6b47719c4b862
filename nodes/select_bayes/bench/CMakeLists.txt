# Labelling cost per view: prepare (SWARP systems, reference depth) and score
# on a constructed textured plane. ctest only checks that it runs (label
# "bench"); figures come from running build/bin/bench_select_bayes directly.
add_executable(bench_select_bayes bench_select_bayes.cpp)
# The family's plane scene fixture and the shared grid segmentation (headers
# only), without the test library's gtest main.
target_include_directories(bench_select_bayes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../tests
  ${PROJECT_SOURCE_DIR}/tests/testutil/include)
target_link_libraries(bench_select_bayes PRIVATE ibrflow_select_bayes benchmark::benchmark)
add_test(NAME bench.select_bayes.smoke
  COMMAND bench_select_bayes --benchmark_filter=/300/ --benchmark_min_time=0.01)
set_tests_properties(bench.select_bayes.smoke PROPERTIES LABELS bench)
