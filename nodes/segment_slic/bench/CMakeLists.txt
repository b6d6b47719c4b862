# Seconds per 1-Mpixel view for the preprocessing nodes (SLIC, depth samples).
# ctest only checks that it runs; figures come from running it directly.
add_executable(bench_preprocess_slic bench_preprocess_slic.cpp)
target_link_libraries(bench_preprocess_slic PRIVATE ibrflow_segment_slic
  ibrflow_depth_samples benchmark::benchmark)
add_test(NAME bench.preprocess_slic.smoke COMMAND bench_preprocess_slic --benchmark_min_time=0.01)
set_tests_properties(bench.preprocess_slic.smoke PROPERTIES LABELS bench)
