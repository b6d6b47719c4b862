# ibr.geometry.floor (thesis App. A): RANSAC floor plane and a superpixel MRF
# assigning the ground to it (graph cut: the alpha-expansion of
# nodes/depth_errors on libmaxflow). Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_floor
  SOURCES floor_labels.cpp floor_photo.cpp floor_plane.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE ibrflow_depth_errors opencv_imgproc)
