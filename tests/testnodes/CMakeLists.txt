# Test nodes: a static library for in-process tests and a plugin for CLI tests,
# built into lib/ibrflow/test-plugins so the runtime never loads them by default.
add_library(ibrflow_testnodes STATIC testnodes.cpp)
target_include_directories(ibrflow_testnodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ibrflow_testnodes PUBLIC ibrflow::core)

add_library(testnodes_plugin MODULE plugin.cpp testnodes.cpp)
target_link_libraries(testnodes_plugin PRIVATE ibrflow::core)
set_target_properties(testnodes_plugin PROPERTIES PREFIX "" OUTPUT_NAME testnodes
  CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/ibrflow/test-plugins)
set(IBRFLOW_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/lib/ibrflow/test-plugins CACHE INTERNAL "")
