# ibr.pose.initial: CAD model pose from boxes (Ceres). Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_pose_initial
  SOURCES nodes.cpp pose.cpp solve.cpp
  PUBLIC ibrflow::core ibrflow::data
  PRIVATE ibrflow_cad_database ibrflow_cad_retrieve Ceres::ceres)
