# DAISY per Mpixel: the layers (what ibr.feature.daisy stores) and dense
# descriptors sampled from them. ctest only checks that it runs (label
# "bench"); figures come from running build/bin/bench_daisy.
add_executable(bench_daisy bench_daisy.cpp)
target_link_libraries(bench_daisy PRIVATE ibrflow_feature_daisy benchmark::benchmark opencv_imgproc TBB::tbb)
add_test(NAME bench.daisy.smoke COMMAND bench_daisy --benchmark_filter=BM_Layers/256 --benchmark_min_time=0.01)
set_tests_properties(bench.daisy.smoke PROPERTIES LABELS bench)
