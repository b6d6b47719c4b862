# Integration tests, fuzz targets and benchmarks that span several layers.
# (Unit tests live next to their code: framework/tests, nodes/*/tests.)
add_subdirectory(testutil)
add_subdirectory(testnodes)
foreach(dir cli plugin_example fuzz bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
