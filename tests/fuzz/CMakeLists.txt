# Fuzzing the graph loader for a bounded time (ctest label "fuzz").
find_program(IBRFLOW_CLANGXX clang++)
if(IBRFLOW_CLANGXX)
  set(IBRFLOW_FUZZ_SECONDS 60 CACHE STRING "How long CI fuzzes the graph loader")
  add_test(NAME fuzz.graph_loader
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/work ${IBRFLOW_FUZZ_SECONDS})
  set_tests_properties(fuzz.graph_loader PROPERTIES LABELS fuzz TIMEOUT 900)
else()
  message(STATUS "clang++ not found: fuzz target not built")
endif()
