# Fuzzing the graph loader and the scene readers for a bounded time each
# (ctest label "fuzz"): all seven together take about 7 x IBRFLOW_FUZZ_SECONDS
# (35 s by default) plus one build of the instrumented sources
# (fuzz.build, run first).
find_program(IBRFLOW_CLANGXX clang++)
if(IBRFLOW_CLANGXX)
  set(IBRFLOW_FUZZ_SECONDS 5 CACHE STRING "How long CI runs each fuzz target, in seconds")
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work)
  add_test(NAME fuzz.build COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${PROJECT_SOURCE_DIR} ${work} 0 build)
  # COST: ctest -j starts the costliest tests first when it has no timings
  # of its own (a clean CI build), so the long ones do not run last, alone.
  set_tests_properties(fuzz.build PROPERTIES LABELS fuzz TIMEOUT 1800 FIXTURES_SETUP ibrflow_fuzz_build COST 100)
  foreach(t graph_loader colmap_text colmap_binary bundler nerf ply image_check)
    add_test(NAME fuzz.${t}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh ${PROJECT_SOURCE_DIR} ${work} ${IBRFLOW_FUZZ_SECONDS} ${t})
    set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT 900 FIXTURES_REQUIRED ibrflow_fuzz_build COST 20)
  endforeach()
else()
  message(STATUS "clang++ not found: fuzz targets not built")
endif()
