# ibr.render.mixed: the selective background with the cars substituted by
# their aligned, morphed models drawn by ULR (thesis §4.5). Registered by
# plugins/objects.
ibrflow_add_node_family(ibrflow_render_mixed
  SOURCES mixed.cpp nodes.cpp sources.cpp view.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl ibrflow_render_ibr opencv_core
  PRIVATE ibrflow_pose_align ibrflow_cad_database ibrflow_mesh_morph opencv_imgproc)
