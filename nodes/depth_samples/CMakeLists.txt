# ibr.depth.samples: MVS points and mesh depth per superpixel (selective IBR,
# thesis ch. 3). Registered by plugins/selective. segment_slic for the shared
# per-view batching helper.
ibrflow_add_node_family(ibrflow_depth_samples
  SOURCES depth_samples.cpp nodes.cpp rasterize.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_segment_slic opencv_core TBB::tbb
  PRIVATE spdlog::spdlog)
