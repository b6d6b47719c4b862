add_executable(ibrflow_mesh_semiconvex_tests hull_test.cpp node_test.cpp)
target_link_libraries(ibrflow_mesh_semiconvex_tests PRIVATE ibrflow_mesh_semiconvex ibrflow_cad_database
  ibrflow_testutil)
# The determinism check also runs on a TORCS car when the shared data is there.
target_compile_definitions(ibrflow_mesh_semiconvex_tests PRIVATE IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(ibrflow_mesh_semiconvex_tests TEST_PREFIX "mesh_semiconvex." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120)
