# ibrflow::data: readers and writers of the on-disk artifact forms that nodes
# share (ImageSet, Metrics, Value, Scene, synthetic ground truth, .npy arrays),
# and the per-view loops of the nodes that work view by view.
# Static and hidden, so every plugin that links it exports nothing but its entry point.
ibrflow_add_node_family(ibrflow_data
  ALIAS ibrflow::data
  SOURCES src/artifact_json.cpp src/image_set.cpp src/labels.cpp src/mesh_refs.cpp src/metrics.cpp src/objects.cpp
    src/npy.cpp src/ply.cpp src/renders.cpp src/scene.cpp src/stats.cpp src/superpixels.cpp src/truth.cpp
    src/view_inputs.cpp src/view_merge.cpp src/features.cpp
  PUBLIC ibrflow::core opencv_core Eigen3::Eigen
  PRIVATE opencv_imgcodecs TBB::tbb)
