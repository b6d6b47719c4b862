# ibrflow_add_plugin(<name> SOURCES <files...> [LINK <targets...>] [OUTPUT_NAME <file stem>])
#
# Builds a node plugin: a MODULE library with hidden symbols except its
# ibrflow_plugin() entry point, placed where the runtime looks for plugins.
# Used in-tree and, through the installed package config, by out-of-tree plugins.
function(ibrflow_add_plugin name)
  cmake_parse_arguments(ARG "" "OUTPUT_NAME" "SOURCES;LINK" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "ibrflow_add_plugin(${name}): no SOURCES given")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ibrflow::core ${ARG_LINK})
  set_target_properties(${name} PROPERTIES
    PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON)
  if(ARG_OUTPUT_NAME)
    set_target_properties(${name} PROPERTIES OUTPUT_NAME ${ARG_OUTPUT_NAME})
  endif()
  if(DEFINED IBRFLOW_PLUGIN_OUTPUT_DIR)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${IBRFLOW_PLUGIN_OUTPUT_DIR}
      INSTALL_RPATH "$ORIGIN/../..")
    install(TARGETS ${name} LIBRARY DESTINATION ${IBRFLOW_PLUGIN_INSTALL_DIR})
  endif()
endfunction()
