# ibr.mvs.patchmatch + ibr.mvs.fuse: multi-view stereo on the CPU (Schönberger
# et al. 2016, Galliani et al. 2015), so photos get dense geometry without
# CUDA. Registered by plugins/scene.
ibrflow_add_node_family(ibrflow_mvs
  SOURCES evaluate.cpp fuse.cpp maps.cpp nodes.cpp patchmatch.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb opencv_imgproc opencv_imgcodecs)
