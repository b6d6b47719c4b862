# ibr.scene.colmap: runs the installed COLMAP on a folder of photos.
add_library(ibrflow_scene_colmap_nodes STATIC colmap_node.cpp subprocess.cpp)
target_include_directories(ibrflow_scene_colmap_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_scene_colmap_nodes PUBLIC ibrflow::core PRIVATE ibrflow::data ibrflow_scene_import)
set_target_properties(ibrflow_scene_colmap_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
