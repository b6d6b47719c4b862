# ibr.scene.synthetic: procedural street, OpenGL renderer of textured meshes
# with ground truth, and the MVS simulation. Registered by plugins/synthetic.
add_library(ibrflow_synthetic_nodes STATIC
  generate.cpp
  model.cpp
  mvs.cpp
  nodes.cpp
  render.cpp
  shaders.cpp
  street.cpp
  textures.cpp
  truth.cpp
)
target_include_directories(ibrflow_synthetic_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_synthetic_nodes
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl opencv_core Eigen3::Eigen
  PRIVATE opencv_imgcodecs TBB::tbb)
set_target_properties(ibrflow_synthetic_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
