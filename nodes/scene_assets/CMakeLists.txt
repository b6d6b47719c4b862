# ibr.scene.assets: scene + car meshes from files, rendered and MVS-simulated
# by the ibr.scene.synthetic pipeline. Registered by plugins/synthetic.
ibrflow_add_node_family(ibrflow_scene_assets
  SOURCES assets.cpp nodes.cpp
  PUBLIC ibrflow_scene_synthetic
  PRIVATE assimp::assimp opencv_imgcodecs opencv_imgproc)
