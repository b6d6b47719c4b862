# Scene import: COLMAP (text, binary, dense), Bundler, NeRF into the scene
# form; writers back to those forms; the `ibrflow scene` command. Registered
# by plugins/scene.
add_library(ibrflow_scene_import STATIC
  src/bundler.cpp
  src/colmap_binary.cpp
  src/colmap_scene.cpp
  src/colmap_text.cpp
  src/command.cpp
  src/export.cpp
  src/finish.cpp
  src/import.cpp
  src/lens.cpp
  src/mesh_io.cpp
  src/nerf.cpp
  src/nodes.cpp
  src/topview.cpp
  src/util.cpp
)
target_include_directories(ibrflow_scene_import PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_scene_import
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d assimp::assimp)
set_target_properties(ibrflow_scene_import PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
