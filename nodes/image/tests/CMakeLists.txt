add_executable(ibrflow_image_tests
  filters_test.cpp
  nodes_test.cpp
  pattern_test.cpp
  quality_test.cpp
)
target_link_libraries(ibrflow_image_tests PRIVATE ibrflow_image ibrflow_testutil
  opencv_imgproc)
gtest_discover_tests(ibrflow_image_tests TEST_PREFIX "image." DISCOVERY_TIMEOUT 30)

# Every saved graph in graphs/ must load, validate against the plugins built
# here, and be byte-identical to what serialize_graph writes for it.
add_executable(ibrflow_graphs_tests graphs_test.cpp)
target_link_libraries(ibrflow_graphs_tests PRIVATE ibrflow::data ibrflow_testutil)
target_compile_definitions(ibrflow_graphs_tests PRIVATE
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  IBRFLOW_PLUGIN_DIR="${IBRFLOW_PLUGIN_OUTPUT_DIR}")
add_dependencies(ibrflow_graphs_tests ibrflow_plugins)
gtest_discover_tests(ibrflow_graphs_tests TEST_PREFIX "graphs." DISCOVERY_TIMEOUT 30)
