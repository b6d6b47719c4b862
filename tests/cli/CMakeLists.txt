# End-to-end tests of the `ibrflow` binary: each runs it as a child process
# against the test node plugin, in a fresh temp folder.
add_executable(ibrflow_cli_tests
  cli_harness.cpp
  inspect_test.cpp
  run_test.cpp
  interrupt_test.cpp
  jobs_test.cpp
  shipped_graph_test.cpp
  sweep_test.cpp
)
target_link_libraries(ibrflow_cli_tests PRIVATE GTest::gtest_main GTest::gmock nlohmann_json::nlohmann_json)
target_compile_definitions(ibrflow_cli_tests PRIVATE
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>"
  IBRFLOW_TEST_PLUGIN_DIR="${IBRFLOW_TEST_PLUGIN_DIR}"
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ibrflow_cli_tests ibrflow testnodes_plugin ibrflow_plugins)
gtest_discover_tests(ibrflow_cli_tests TEST_PREFIX "cli." PROPERTIES TIMEOUT 60)

# The shipped selective-IBR and photos graphs end to end (slower: their own binary and timeout).
add_executable(ibrflow_selective_graph_tests cli_harness.cpp selective_graph_test.cpp photos_graph_test.cpp)
target_link_libraries(ibrflow_selective_graph_tests PRIVATE GTest::gtest_main GTest::gmock
  nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
target_compile_definitions(ibrflow_selective_graph_tests PRIVATE
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>"
  IBRFLOW_TEST_PLUGIN_DIR="${IBRFLOW_TEST_PLUGIN_DIR}"
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ibrflow_selective_graph_tests ibrflow testnodes_plugin ibrflow_plugins)
gtest_discover_tests(ibrflow_selective_graph_tests TEST_PREFIX "cli." PROPERTIES TIMEOUT 400)

# Hardening regressions end to end (ctest -L hardening), one test per item.
add_executable(ibrflow_cli_hardening_tests cli_harness.cpp hardening_test.cpp)
target_link_libraries(ibrflow_cli_hardening_tests PRIVATE GTest::gtest_main GTest::gmock
  nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
target_compile_definitions(ibrflow_cli_hardening_tests PRIVATE
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>"
  IBRFLOW_TEST_PLUGIN_DIR="${IBRFLOW_TEST_PLUGIN_DIR}"
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(ibrflow_cli_hardening_tests ibrflow testnodes_plugin ibrflow_plugins)
gtest_discover_tests(ibrflow_cli_hardening_tests TEST_PREFIX "hardening.cli." PROPERTIES LABELS hardening
  TIMEOUT 180)
