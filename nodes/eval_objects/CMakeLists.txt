# ibr.eval.objects: the car chain of thesis ch. 4 (detection, multi-view
# objects, CAD retrieval, initial pose) scored against a synthetic scene's
# ground truth, with per-car crops for ibr.eval.report. Registered by
# plugins/objects.
ibrflow_add_node_family(ibrflow_eval_objects
  SOURCES cars.cpp crops.cpp nodes.cpp score.cpp
  PUBLIC ibrflow::core ibrflow::data
  PRIVATE ibrflow_cad_database opencv_imgproc opencv_imgcodecs)
