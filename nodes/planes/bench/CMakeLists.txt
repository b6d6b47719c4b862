# Seconds per 1-Mpixel view of depth synthesis and plane fitting. ctest only
# checks that it runs (label "bench"); figures come from running it directly.
add_executable(bench_preprocess_planes bench_preprocess_planes.cpp)
target_link_libraries(bench_preprocess_planes PRIVATE ibrflow_planes benchmark::benchmark)
add_test(NAME bench.preprocess_planes.smoke
  COMMAND bench_preprocess_planes --benchmark_filter=/1500$ --benchmark_min_time=0.01)
set_tests_properties(bench.preprocess_planes.smoke PROPERTIES LABELS bench)
