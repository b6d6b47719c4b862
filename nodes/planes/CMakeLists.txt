# A plane per superpixel (thesis 3.3.2): sphere filter, weighted RANSAC,
# stability and grazing-angle tests. Registered by plugins/selective.
add_library(ibrflow_planes_nodes STATIC
  nodes.cpp
  plane_fit.cpp
  view_planes.cpp
)
target_include_directories(ibrflow_planes_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_planes_nodes
  PUBLIC ibrflow::core ibrflow::data ibrflow_depth_synthesis_nodes opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc TBB::tbb)
set_target_properties(ibrflow_planes_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
