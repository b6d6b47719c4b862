# ibr.scene.colmap: runs the installed COLMAP on a folder of photos.
ibrflow_add_node_family(ibrflow_scene_colmap
  SOURCES colmap_node.cpp subprocess.cpp
  PUBLIC ibrflow::core
  PRIVATE ibrflow::data ibrflow_scene_import)
