# ibr.scene.assets: scene + car meshes from files, rendered and MVS-simulated
# by the ibr.scene.synthetic pipeline. Registered by plugins/synthetic.
ibrflow_add_node_family(ibrflow_assets_nodes
  SOURCES assets.cpp nodes.cpp
  PUBLIC ibrflow_synthetic_nodes
  PRIVATE assimp::assimp opencv_imgcodecs opencv_imgproc)
