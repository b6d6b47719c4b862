# ibr.depth.errors (thesis 5.2): where a view's depth is wrong, from DAISY
# photo-consistency and a 4-label MRF solved by alpha-expansion on Debian's
# libmaxflow (GPL-3.0+, as ibrflow). Registered by plugins/depth.
ibrflow_add_node_family(ibrflow_depth_errors
  SOURCES errors.cpp evaluate.cpp expansion.cpp nodes.cpp plane_depth_eval.cpp proxy_depth.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_feature_daisy opencv_core Eigen3::Eigen
  PRIVATE PkgConfig::MAXFLOW TBB::tbb opencv_imgproc opencv_imgcodecs)
