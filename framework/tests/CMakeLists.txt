# Unit tests of the framework. Test plugins that must fail to load are built
# into their own folder, apart from the good test plugin.
set(_bad_dir ${PROJECT_BINARY_DIR}/lib/ibrflow/test-bad-plugins)
foreach(p bad_abi no_entry dup_type throws)
  add_library(test_plugin_${p} MODULE plugins/${p}.cpp)
  target_link_libraries(test_plugin_${p} PRIVATE ibrflow::core)
  set_target_properties(test_plugin_${p} PROPERTIES PREFIX "" OUTPUT_NAME ${p}
    CXX_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${_bad_dir})
  list(APPEND _bad_plugins test_plugin_${p})
endforeach()

# A second good plugin, on its own: the plugin index tests pair it with testnodes.
set(_other_dir ${PROJECT_BINARY_DIR}/lib/ibrflow/test-other-plugins)
add_library(test_plugin_other_types MODULE plugins/other_types.cpp)
target_link_libraries(test_plugin_other_types PRIVATE ibrflow::core)
set_target_properties(test_plugin_other_types PROPERTIES PREFIX "" OUTPUT_NAME other_types
  CXX_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${_other_dir})

add_executable(framework_tests
  test_cache.cpp test_chunks.cpp test_executor.cpp test_hash.cpp test_params.cpp test_plugin_index.cpp test_registry.cpp
  test_strokes.cpp test_sweep.cpp test_util.cpp test_validate.cpp)
target_link_libraries(framework_tests PRIVATE ibrflow::core ibrflow_testnodes ibrflow_testutil)
target_compile_definitions(framework_tests PRIVATE
  IBRFLOW_BAD_PLUGIN_DIR="${_bad_dir}"
  IBRFLOW_TEST_PLUGIN_DIR="${PROJECT_BINARY_DIR}/lib/ibrflow/test-plugins"
  IBRFLOW_OTHER_PLUGIN_DIR="${_other_dir}")
add_dependencies(framework_tests ${_bad_plugins} testnodes_plugin test_plugin_other_types)
gtest_discover_tests(framework_tests TEST_PREFIX "framework." DISCOVERY_TIMEOUT 30)

# Hardening regressions (ctest -L hardening): one test per item of the issue.
add_executable(framework_hardening_tests test_hardening.cpp test_util.cpp)
target_link_libraries(framework_hardening_tests PRIVATE ibrflow::core ibrflow_testnodes ibrflow_testutil)
gtest_discover_tests(framework_hardening_tests TEST_PREFIX "hardening.framework." DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS hardening TIMEOUT 60)
