# Unit tests of the editor model (no window).
add_executable(ibrflow_editor_model_tests
  document_test.cpp
  files_test.cpp
  run_controller_test.cpp
  stroke_editor_test.cpp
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
# The editor is a client of the framework: no source under editor/ includes a
# node family's header, and the binary holds no node family's code (symbols
# of a namespace other than the framework's, the data layer's and its own).
add_test(NAME editor.includes_no_node_header
  COMMAND sh -c "! grep -rnE '#include [<\"]ibrflow/(render_ibr|viewer|warp|segment_slic|depth_samples|depth_synthesis|planes|select_bayes|eval|scene|synthetic|image)/' '${PROJECT_SOURCE_DIR}/editor'")
if(TARGET ibrflow-editor)
  find_program(IBRFLOW_NM nm REQUIRED)
  add_test(NAME editor.binary_links_no_node_library
    COMMAND sh -c "${IBRFLOW_NM} -C \"$1\" | grep -oE 'ibrflow::[a-z_0-9]+::' | sort -u > ns.txt; cat ns.txt; ! grep -vxE 'ibrflow::(data|editor|view|detail|gl)::' ns.txt && ! ldd \"$1\" | grep -E 'libibrflow_'"
            sh $<TARGET_FILE:ibrflow-editor>)
  add_executable(ibrflow_editor_binary_tests editor_script_test.cpp)
  target_link_libraries(ibrflow_editor_binary_tests PRIVATE ibrflow_testutil ibrflow::data PkgConfig::STB)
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
