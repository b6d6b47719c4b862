# Evaluation of held-out renders: per-run metrics against the reference views
# and ground truth, and the HTML/JSON/CSV report comparing the runs.
# Registered by plugins/eval. Truth (material and depth maps) is read by
# ibrflow::data, so evaluation does not link the GL renderer; the image family
# gives PSNR/SSIM and resizing.
ibrflow_add_node_family(ibrflow_eval
  SOURCES capture_views.cpp color_fit.cpp encode.cpp frame_metrics.cpp metrics_node.cpp nodes.cpp pareto.cpp
    photo_protocol.cpp report_data.cpp report_html.cpp report_node.cpp seeds_node.cpp seen_counts.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE ibrflow_image opencv_imgproc opencv_imgcodecs opencv_quality)
