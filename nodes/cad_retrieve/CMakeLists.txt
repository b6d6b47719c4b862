# ibr.cad.retrieve: multi-view CAD model retrieval. Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_cad_retrieve
  SOURCES nodes.cpp retrieve.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_cad_database opencv_core)
