# ibr.segment.slic: SLIC oversegmentation with superpixel features (selective
# IBR, thesis ch. 3). Registered by plugins/selective.
ibrflow_add_node_family(ibrflow_segment_slic
  SOURCES nodes.cpp slic.cpp
  PUBLIC ibrflow::core ibrflow::data opencv_core TBB::tbb
  PRIVATE opencv_imgproc opencv_ximgproc spdlog::spdlog)
