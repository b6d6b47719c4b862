# ibr.feature.daisy: dense DAISY descriptors (Tola et al. 2010), written here
# since Debian's OpenCV has no xfeatures2d. Registered by plugins/depth.
ibrflow_add_node_family(ibrflow_feature_daisy
  SOURCES daisy.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE TBB::tbb opencv_imgproc)
