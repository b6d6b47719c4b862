# Unit tests of the editor model (no window).
add_executable(ibrflow_editor_model_tests
  document_test.cpp
  files_test.cpp
  run_controller_test.cpp
)
target_link_libraries(ibrflow_editor_model_tests PRIVATE ibrflow_editor_model ibrflow_testnodes
  ibrflow_testutil GTest::gmock)
target_compile_definitions(ibrflow_editor_model_tests PRIVATE IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ibrflow_editor_model_tests TEST_PREFIX "editor." PROPERTIES TIMEOUT 60)

# Preview decoding of artifacts (no window).
add_executable(ibrflow_editor_preview_tests preview_test.cpp)
target_link_libraries(ibrflow_editor_preview_tests PRIVATE ibrflow_editor_preview ibrflow::data
  ibrflow_testutil opencv_imgcodecs)
gtest_discover_tests(ibrflow_editor_preview_tests TEST_PREFIX "editor." PROPERTIES TIMEOUT 60)

# The editor binary under xvfb-run (skipped where it is not installed). The
# screenshots and the saved graph stay in test-artifacts/editor for CI to keep.
if(TARGET ibrflow-editor)
  add_executable(ibrflow_editor_binary_tests editor_script_test.cpp)
  target_link_libraries(ibrflow_editor_binary_tests PRIVATE ibrflow_testutil PkgConfig::STB)
  target_compile_definitions(ibrflow_editor_binary_tests PRIVATE
    IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    IBRFLOW_EDITOR_BIN="$<TARGET_FILE:ibrflow-editor>"
    IBRFLOW_EDITOR_ARTIFACTS="${PROJECT_BINARY_DIR}/test-artifacts/editor"
    IBRFLOW_PLUGIN_DIR="${IBRFLOW_PLUGIN_OUTPUT_DIR}"
    IBRFLOW_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/lib/ibrflow/test-plugins")
  add_dependencies(ibrflow_editor_binary_tests ibrflow-editor testnodes_plugin)
  # The plugins the scripted graph and its validation load.
  add_dependencies(ibrflow_editor_binary_tests ibrflow_plugins)
  gtest_discover_tests(ibrflow_editor_binary_tests TEST_PREFIX "editor." PROPERTIES TIMEOUT 120
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
