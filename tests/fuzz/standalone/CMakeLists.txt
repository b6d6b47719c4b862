# Built with clang by run_fuzz.sh, apart from the main build: libFuzzer needs
# the loader's own sources instrumented.
cmake_minimum_required(VERSION 3.25)
project(ibrflow_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
# -O1 with line tables only (for the sanitizers' reports): the build runs
# cold in every CI run, and full debug info made it 1.15x slower. Not -O0:
# it compiles 1.5x faster, but the graph loader then runs 12x fewer inputs
# in its bounded time (JSON parsing unoptimised).
set(fuzz_opt -O1 -gline-tables-only -DNDEBUG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(spdlog 1.10 REQUIRED CONFIG)
set(src ${CMAKE_CURRENT_SOURCE_DIR}/../../../framework)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB 2021.8 REQUIRED CONFIG)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(assimp 5.2 REQUIRED CONFIG)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
set(sanitize -fsanitize=fuzzer,address,undefined)

# The framework sources every target needs, instrumented once.
# -fsanitize=fuzzer-no-link: instrumented for coverage, main() left to the targets.
add_library(fuzz_framework STATIC
  ${src}/src/artifact.cpp ${src}/src/data_types.cpp ${src}/src/elf_check.cpp ${src}/src/fsutil.cpp
  ${src}/src/graph.cpp ${src}/src/hash.cpp ${src}/src/json_io.cpp ${src}/src/node.cpp ${src}/src/params.cpp
  ${src}/src/plugin_index.cpp ${src}/src/registry.cpp ${src}/src/validate.cpp)
target_include_directories(fuzz_framework PUBLIC ${src}/include)
target_compile_options(fuzz_framework PUBLIC -fno-sanitize-recover=undefined
  PRIVATE ${fuzz_opt} -fsanitize=fuzzer-no-link,address,undefined)
target_link_libraries(fuzz_framework PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog OpenSSL::Crypto ${CMAKE_DL_LIBS})
# Precompiled: json and spdlog are most of each source's compile time, and
# this build runs cold in every CI run.
set(fuzz_pch <nlohmann/json.hpp> <spdlog/spdlog.h> <filesystem> <functional> <map> <string> <vector>)
target_precompile_headers(fuzz_framework PRIVATE ${fuzz_pch})

add_executable(fuzz_graph_loader ${CMAKE_CURRENT_SOURCE_DIR}/../fuzz_graph_loader.cpp)
target_compile_options(fuzz_graph_loader PRIVATE ${fuzz_opt} ${sanitize})
target_link_options(fuzz_graph_loader PRIVATE ${sanitize})
target_link_libraries(fuzz_graph_loader PRIVATE fuzz_framework)

# The scene readers' fuzzers: the readers and what they call (scene form,
# importers) instrumented, in one library they share.
add_library(fuzz_scene_readers STATIC
  ${root}/nodes/data/src/artifact_json.cpp ${root}/nodes/data/src/npy.cpp ${root}/nodes/data/src/ply.cpp
  ${root}/nodes/data/src/scene.cpp ${root}/nodes/data/src/stats.cpp
  ${root}/nodes/scene_import/src/bundler.cpp ${root}/nodes/scene_import/src/colmap_binary.cpp
  ${root}/nodes/scene_import/src/colmap_scene.cpp ${root}/nodes/scene_import/src/colmap_text.cpp
  ${root}/nodes/scene_import/src/export.cpp ${root}/nodes/scene_import/src/finish.cpp
  ${root}/nodes/scene_import/src/import.cpp ${root}/nodes/scene_import/src/lens.cpp
  ${root}/nodes/scene_import/src/mesh_io.cpp ${root}/nodes/scene_import/src/nerf.cpp
  ${root}/nodes/scene_import/src/util.cpp)
target_include_directories(fuzz_scene_readers PUBLIC ${root}/nodes/data/include
  ${root}/nodes/data/src ${root}/nodes/scene_import/include ${root}/nodes/scene_import/src)
target_compile_options(fuzz_scene_readers PRIVATE ${fuzz_opt} -fsanitize=fuzzer-no-link,address,undefined)
target_link_libraries(fuzz_scene_readers PUBLIC fuzz_framework Eigen3::Eigen
  TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d assimp::assimp)
target_precompile_headers(fuzz_scene_readers PRIVATE ${fuzz_pch} <opencv2/core.hpp> <Eigen/Core>)
foreach(t colmap_text colmap_binary bundler nerf ply image_check)
  set(file ${t})
  if(t MATCHES "^colmap_")
    set(file colmap)
  endif()
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/../fuzz_${file}.cpp)
  target_compile_options(fuzz_${t} PRIVATE ${fuzz_opt} ${sanitize})
  target_link_options(fuzz_${t} PRIVATE ${sanitize})
  target_link_libraries(fuzz_${t} PRIVATE fuzz_scene_readers)
endforeach()
target_compile_definitions(fuzz_colmap_binary PRIVATE FUZZ_COLMAP_BINARY=1)
