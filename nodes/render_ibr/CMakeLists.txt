# The OpenGL renderers of selective IBR (thesis ch. 3): FPLAN, PLAN, SWARP,
# Selective and ULR, as a class for any current GL context and as nodes
# ibr.render.*. Registered by plugins/selective; ibr.render.path (videos) is
# nodes/render_path.
ibrflow_add_node_family(ibrflow_render_ibr
  SOURCES gl_util.cpp hole_fill.cpp node_params.cpp node_session.cpp nodes.cpp patches.cpp renderer.cpp
    shaders.cpp sources.cpp ulr.cpp view.cpp views.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl ibrflow_warp opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb)
