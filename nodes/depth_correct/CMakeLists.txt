# ibr.depth.correct (thesis 5.2): depth samples without those the
# depth-error labels flag, for a second depth synthesis. Registered by
# plugins/depth.
ibrflow_add_node_family(ibrflow_depth_correct
  SOURCES correct.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE ibrflow_depth_errors)
