# The out-of-tree plugin template (plugins/example), built by a user's route:
# install this build, build the template against the installed package, load it.
add_executable(load_example load_example.cpp)
target_link_libraries(load_example PRIVATE ibrflow::core)

set(_ibrflow_cli "")
if(TARGET ibrflow)
  set(_ibrflow_cli $<TARGET_FILE:ibrflow>)
endif()
add_test(NAME plugin.example_out_of_tree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build_example.sh
    ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/plugins/example
    $<TARGET_FILE:load_example> "${CMAKE_GENERATOR}" ${CMAKE_CXX_COMPILER} "${_ibrflow_cli}")
# RUN_SERIAL: `cmake --install` reads every installed target of this build.
set_tests_properties(plugin.example_out_of_tree PROPERTIES LABELS plugin TIMEOUT 600
  RUN_SERIAL TRUE)
