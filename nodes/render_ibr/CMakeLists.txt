# The OpenGL renderers of selective IBR (thesis ch. 3): FPLAN, PLAN, SWARP,
# Selective and ULR, as a class for any current GL context and as nodes
# ibr.render.*, and ibr.render.path (fly-through frames + MP4, scored against
# the synthetic street's truth). Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_render_ibr
  SOURCES gl_util.cpp hole_fill.cpp node_params.cpp node_session.cpp nodes.cpp path_node.cpp patches.cpp renderer.cpp
    shaders.cpp sources.cpp ulr.cpp view.cpp views.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl ibrflow_warp opencv_core Eigen3::Eigen
  PRIVATE ibrflow::view ibrflow_scene_synthetic opencv_videoio TBB::tbb)
