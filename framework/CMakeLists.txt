# The core library: node API, registry, plugins, graphs, cache, executor.
# Shared, so that plugins and the host use one copy of the registry code.
add_library(ibrflow_core SHARED
  src/artifact.cpp
  src/cache.cpp
  src/chunks.cpp
  src/data_types.cpp
  src/elf_check.cpp
  src/executor.cpp
  src/fsutil.cpp
  src/graph.cpp
  src/hash.cpp
  src/jobs.cpp
  src/json_io.cpp
  src/node.cpp
  src/node_context.cpp
  src/params.cpp
  src/plan.cpp
  src/provenance.cpp
  src/plugin_index.cpp
  src/registry.cpp
  src/run_stats.cpp
  src/strokes.cpp
  src/sweep.cpp
  src/validate.cpp
  src/view.cpp
)
add_library(ibrflow::core ALIAS ibrflow_core)
set_target_properties(ibrflow_core PROPERTIES OUTPUT_NAME ibrflow EXPORT_NAME core
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(ibrflow_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(ibrflow_core
  PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE TBB::tbb OpenSSL::Crypto ${CMAKE_DL_LIBS} Threads::Threads)

add_subdirectory(cli)
add_subdirectory(gl)
add_subdirectory(view)
if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
