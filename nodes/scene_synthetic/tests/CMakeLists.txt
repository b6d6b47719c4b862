add_executable(ibrflow_synthetic_tests
  district_test.cpp
  gl_test.cpp
  mvs_test.cpp
  node_test.cpp
  render_test.cpp
)
target_link_libraries(ibrflow_synthetic_tests PRIVATE ibrflow_scene_synthetic ibrflow_testutil
  opencv_imgcodecs opencv_imgproc TBB::tbb)
# Rendering runs on llvmpipe in CI: give discovery and the tests room.
gtest_discover_tests(ibrflow_synthetic_tests TEST_PREFIX "synthetic." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)

add_executable(bench_synthetic bench_synthetic.cpp)
target_link_libraries(bench_synthetic PRIVATE ibrflow_scene_synthetic benchmark::benchmark)
add_test(NAME bench.synthetic.smoke COMMAND bench_synthetic --benchmark_min_time=0.01
  --benchmark_filter=Small)
set_tests_properties(bench.synthetic.smoke PROPERTIES LABELS bench TIMEOUT 300)
