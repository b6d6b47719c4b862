# ibr.detect.multiview: per-view boxes grouped into 3D objects. Registered by
# plugins/objects.
ibrflow_add_node_family(ibrflow_detect_multiview
  SOURCES group.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data)
