# ibr.scene.triangulate: sparse points for known poses (NeRF captures),
# from SIFT matches along the epipolar lines. Registered by plugins/scene.
ibrflow_add_node_family(ibrflow_scene_triangulate
  SOURCES nodes.cpp triangulate.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb opencv_imgproc opencv_features2d)
