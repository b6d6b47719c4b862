# How superpixels of a source view move into a target camera (thesis 3.3):
# FPLAN, PLAN and SWARP on the CPU, in double precision. A library for the
# labelling and rendering node families; it registers no node itself.
ibrflow_add_node_family(ibrflow_warp
  SOURCES source_view.cpp swarp_system.cpp superpixel_map.cpp
  PUBLIC ibrflow::data opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb)
