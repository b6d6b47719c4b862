# `ibrflow view`: the interactive window around the render_ibr renderers.
# Registered as a plugin command by plugins/view (view.so), the only plugin
# that needs a window system.
find_package(glfw3 REQUIRED)
ibrflow_add_node_family(ibrflow_viewer
  SOURCES command.cpp fly_camera.cpp graph_sources.cpp window.cpp
  PUBLIC ibrflow::core ibrflow::data Eigen3::Eigen
  PRIVATE ibrflow_render_ibr glfw opencv_imgcodecs opencv_imgproc ${CMAKE_DL_LIBS})
