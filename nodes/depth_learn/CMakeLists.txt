# ibr.depth.learn + ibr.depth.refine (thesis 5.3): a depth correction learned
# from synthetic truth, a small CNN on Debian's CPU libtorch (refiner.cpp is
# the only source that includes it). Registered by plugins/depth.
ibrflow_add_node_family(ibrflow_depth_learn
  SOURCES inputs.cpp nodes.cpp refiner.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE ibrflow_depth_errors opencv_imgproc torch)
