# Evaluation of held-out renders (issue 5): per-run metrics against the
# reference views and ground truth, and the HTML/JSON/CSV report comparing
# the runs. Registered by a plugin in plugins/ (wired by the lead).
add_library(ibrflow_eval_nodes STATIC
  encode.cpp
  frame_metrics.cpp
  metrics_node.cpp
  nodes.cpp
  pareto.cpp
  report_data.cpp
  report_html.cpp
  report_node.cpp
)
target_include_directories(ibrflow_eval_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Truth (material and depth maps) is read by ibrflow::data, so evaluation does
# not link the GL renderer; the image family gives PSNR/SSIM and resizing.
target_link_libraries(ibrflow_eval_nodes
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE ibrflow_image_nodes opencv_imgproc opencv_imgcodecs opencv_quality)
set_target_properties(ibrflow_eval_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
