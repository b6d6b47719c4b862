# Import of the castle model (binary and text). Figures come from running
# build/bin/bench_scene_import directly; ctest only checks that it runs.
add_executable(bench_scene_import bench_scene_import.cpp)
target_link_libraries(bench_scene_import PRIVATE ibrflow_scene_import benchmark::benchmark)
target_compile_definitions(bench_scene_import PRIVATE IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
add_test(NAME scene_import.bench.smoke COMMAND bench_scene_import --benchmark_min_time=0.01)
set_tests_properties(scene_import.bench.smoke PROPERTIES LABELS bench)
