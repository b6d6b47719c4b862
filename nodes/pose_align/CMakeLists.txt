# ibr.pose.align: multi-view alignment of the posed CAD models (Ceres).
# Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_pose_align
  SOURCES align.cpp match.cpp nodes.cpp raster.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE ibrflow_cad_database Ceres::ceres opencv_imgproc)
