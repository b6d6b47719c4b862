# Frame time per method on a synthetic street. ctest only checks that it runs
# (label "bench"); figures come from running build/bin/bench_render_ibr.
add_executable(bench_render_ibr bench_render_ibr.cpp)
target_link_libraries(bench_render_ibr PRIVATE ibrflow_render_ibr ibrflow_scene_synthetic
  ibrflow_segment_slic ibrflow_depth_samples ibrflow_depth_synthesis
  ibrflow_planes benchmark::benchmark TBB::tbb)
add_test(NAME bench.render_ibr.smoke
  COMMAND bench_render_ibr --benchmark_filter=BM_Frame/method:0/ --benchmark_min_time=0.01)
set_tests_properties(bench.render_ibr.smoke PROPERTIES LABELS bench)
