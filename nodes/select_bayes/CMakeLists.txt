# Bayesian labelling (thesis 3.4): the MAP rendering method per superpixel.
# Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_select_bayes
  SOURCES likelihood.cpp nodes.cpp prepare.cpp report.cpp score.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_warp ibrflow_depth_synthesis opencv_core
    Eigen3::Eigen
  PRIVATE opencv_imgproc opencv_imgcodecs TBB::tbb)
