# ibr.cad.database: normalised car meshes rendered from fixed viewpoints, with
# HOG descriptors (hog.h, shared by detection and retrieval), and procedural
# car meshes for tests and the demo. Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_cad_database
  SOURCES build.cpp database.cpp hog.cpp nodes.cpp procedural.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_scene_synthetic opencv_core
  PRIVATE ibrflow_scene_assets opencv_imgcodecs opencv_imgproc)
