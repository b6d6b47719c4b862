# ibr.scene.assets: scene + car meshes from files, rendered and MVS-simulated
# by the ibr.scene.synthetic pipeline. Registered by plugins/synthetic.
add_library(ibrflow_assets_nodes STATIC
  assets.cpp
  nodes.cpp
)
target_include_directories(ibrflow_assets_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_assets_nodes
  PUBLIC ibrflow_synthetic_nodes
  PRIVATE assimp::assimp opencv_imgcodecs opencv_imgproc)
set_target_properties(ibrflow_assets_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
