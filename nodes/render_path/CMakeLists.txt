# ibr.render.path: fly-through frames + MP4 of any selective-IBR render
# method along a camera path, scored against the synthetic street's truth.
# Registered by plugins/video, apart from the renderers, so only this plugin
# links OpenCV's video I/O.
ibrflow_add_node_family(ibrflow_render_path
  SOURCES path_node.cpp
  PUBLIC ibrflow::core
  PRIVATE ibrflow_render_ibr ibrflow::view ibrflow_scene_synthetic opencv_videoio TBB::tbb)
