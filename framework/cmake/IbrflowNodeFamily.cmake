# ibrflow_add_node_family(<target> SOURCES <files...> [PUBLIC <deps...>] [PRIVATE <deps...>]
#                         [ALIAS <name>])
#
# One node family = one folder: a static library of its algorithms and node
# descriptors (registered by a plugin in plugins/), its public headers under
# include/, and, when tests are built, its tests/ and bench/ folders. Symbols
# stay hidden, so a plugin that links families exports only its entry point.
function(ibrflow_add_node_family name)
  cmake_parse_arguments(ARG "" "ALIAS" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "ibrflow_add_node_family(${name}): no SOURCES given")
  endif()
  add_library(${name} STATIC ${ARG_SOURCES})
  if(ARG_ALIAS)
    add_library(${ARG_ALIAS} ALIAS ${name})
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  endif()
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  set_target_properties(${name} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(IBRFLOW_BUILD_TESTS)
    foreach(sub tests bench)
      if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
        add_subdirectory(${sub})
      endif()
    endforeach()
  endif()
endfunction()
