# ibr.color.harmonize (thesis App. C): per-view colour maps into the median
# colour space of the reconstructed points. Registered by plugins/scene.
ibrflow_add_node_family(ibrflow_color_harmonize
  SOURCES harmonize.cpp local.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE opencv_ximgproc)
