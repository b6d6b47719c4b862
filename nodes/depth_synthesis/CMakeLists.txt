# Depth synthesis (Chaurasia et al. 2013) for superpixels without enough
# depth samples, plus the per-superpixel helpers the planes family shares.
# Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_depth_synthesis
  SOURCES nodes.cpp support.cpp synthesis.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb)
