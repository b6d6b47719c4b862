# Google Benchmark executables. Not run as timed tests: ctest only checks that
# each runs (label "bench", one short repetition); figures come from running
# the binaries directly.
add_executable(bench_executor bench_executor.cpp)
target_link_libraries(bench_executor PRIVATE ibrflow::core ibrflow_testnodes benchmark::benchmark)
add_test(NAME bench.executor.smoke COMMAND bench_executor --benchmark_filter=Cached50$ --benchmark_min_time=0.01)
set_tests_properties(bench.executor.smoke PROPERTIES LABELS bench)
