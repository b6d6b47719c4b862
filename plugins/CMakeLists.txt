# One folder per plugin (a shared library loaded at run time). plugins/example is
# the out-of-tree template: it is built by a test against the installed package, not here.
file(GLOB _node_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS _node_dirs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt AND NOT dir STREQUAL "example")
    add_subdirectory(${dir})
  endif()
endforeach()
