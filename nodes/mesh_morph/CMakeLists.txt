# ibr.mesh.morph: ARAP morphing of the aligned CAD models onto the photos'
# silhouettes (thesis §4.6.2). Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_mesh_morph
  SOURCES arap.cpp morph.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_pose_align ibrflow_mesh_semiconvex
  PRIVATE ibrflow_cad_database)
