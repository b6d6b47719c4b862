# Leave-views-out split of a scene (benchmarks). Registered by plugins/scene.
ibrflow_add_node_family(ibrflow_scene_split
  SOURCES nodes.cpp split.cpp
  PUBLIC ibrflow::core ibrflow::data)
