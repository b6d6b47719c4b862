# Built with clang by run_fuzz.sh, apart from the main build: libFuzzer needs
# the loader's own sources instrumented.
cmake_minimum_required(VERSION 3.25)
project(ibrflow_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(spdlog 1.10 REQUIRED CONFIG)
set(src ${CMAKE_CURRENT_SOURCE_DIR}/../../../framework)
add_executable(fuzz_graph_loader ${CMAKE_CURRENT_SOURCE_DIR}/../fuzz_graph_loader.cpp
  ${src}/src/data_types.cpp ${src}/src/elf_check.cpp ${src}/src/fsutil.cpp ${src}/src/graph.cpp ${src}/src/hash.cpp ${src}/src/json_io.cpp
  ${src}/src/node.cpp ${src}/src/params.cpp ${src}/src/registry.cpp ${src}/src/validate.cpp)
target_include_directories(fuzz_graph_loader PRIVATE ${src}/include)
target_compile_options(fuzz_graph_loader PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(fuzz_graph_loader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_graph_loader PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog ${CMAKE_DL_LIBS})
