# Image nodes: procedural test pattern, blur, resize, PSNR/SSIM. Reused by the
# evaluation nodes, registered by plugins/image.
ibrflow_add_node_family(ibrflow_image
  SOURCES filters.cpp nodes.cpp pattern.cpp quality.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE opencv_imgproc opencv_quality)
