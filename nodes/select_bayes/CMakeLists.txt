# Bayesian labelling (thesis 3.4): the MAP rendering method per superpixel.
# Registered by plugins/selective.
add_library(ibrflow_select_bayes_nodes STATIC
  likelihood.cpp
  nodes.cpp
  prepare.cpp
  report.cpp
  score.cpp
)
target_include_directories(ibrflow_select_bayes_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_select_bayes_nodes
  PUBLIC ibrflow::core ibrflow::data ibrflow_warp ibrflow_depth_synthesis_nodes opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_imgcodecs TBB::tbb)
set_target_properties(ibrflow_select_bayes_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
