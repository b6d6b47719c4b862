# A plane per superpixel (thesis 3.3.2): sphere filter, weighted RANSAC,
# stability and grazing-angle tests. Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_planes
  SOURCES nodes.cpp plane_fit.cpp view_planes.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_depth_synthesis opencv_core Eigen3::Eigen
  PRIVATE opencv_imgproc TBB::tbb)
