# Depth synthesis (Chaurasia et al. 2013) for superpixels without enough
# depth samples, plus the per-superpixel helpers the planes family shares.
# Registered by plugins/selective.
add_library(ibrflow_depth_synthesis_nodes STATIC
  nodes.cpp
  support.cpp
  synthesis.cpp
  view_inputs.cpp
)
target_include_directories(ibrflow_depth_synthesis_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_depth_synthesis_nodes
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb)
set_target_properties(ibrflow_depth_synthesis_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
