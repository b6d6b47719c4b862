# ibr.eval.cars: the aligned cars (thesis §4.5) scored against a synthetic
# scene's truth: silhouette IoU initial -> aligned, pose errors, seconds per
# car. Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_eval_cars
  SOURCES nodes.cpp score.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_eval_objects
  PRIVATE ibrflow_cad_database ibrflow_mesh_morph ibrflow_pose_align opencv_imgproc)
