# ibr.scene.synthetic: procedural street, OpenGL renderer of textured meshes
# with ground truth, and the MVS simulation. Registered by plugins/synthetic.
ibrflow_add_node_family(ibrflow_scene_synthetic
  SOURCES district.cpp exposure.cpp generate.cpp model.cpp mvs.cpp nodes.cpp render.cpp shaders.cpp street.cpp textures.cpp
    truth.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl opencv_core Eigen3::Eigen
  PRIVATE opencv_imgcodecs TBB::tbb)
