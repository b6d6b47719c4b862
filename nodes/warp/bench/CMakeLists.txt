# Per-frame SWARP cost: solving every superpixel of one view for one target
# camera, per_frame vs prefactored, one thread vs TBB. ctest only checks that
# it runs (label "bench"); figures come from running build/bin/bench_warp.
add_executable(bench_warp bench_warp.cpp)
target_link_libraries(bench_warp PRIVATE ibrflow_warp benchmark::benchmark TBB::tbb)
add_test(NAME bench.warp.smoke
  COMMAND bench_warp --benchmark_filter=BM_SolveView/prefactored:./serial:1 --benchmark_min_time=0.01)
set_tests_properties(bench.warp.smoke PROPERTIES LABELS bench)
