# PatchMatch cost per view at the size a 1-Mpixel photo is matched at by
# default (scale 0.5: 512 x 384), 4 sources. ctest only checks that it runs
# (label "bench"); figures come from running build/bin/bench_patchmatch.
add_executable(bench_patchmatch bench_patchmatch.cpp)
target_include_directories(bench_patchmatch PRIVATE ../tests)
target_link_libraries(bench_patchmatch PRIVATE ibrflow_mvs benchmark::benchmark opencv_imgproc)
add_test(NAME bench.patchmatch.smoke
  COMMAND bench_patchmatch --benchmark_filter=BM_Photometric/64 --benchmark_min_time=0.01)
set_tests_properties(bench.patchmatch.smoke PROPERTIES LABELS bench)
