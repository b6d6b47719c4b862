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
