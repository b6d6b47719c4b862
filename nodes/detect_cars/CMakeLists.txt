# ibr.detect.train + ibr.detect.cars: a car detector trained from the CAD
# database, HOG + linear SVM or a small CNN (libtorch). Registered by
# plugins/objects.
ibrflow_add_node_family(ibrflow_detect_cars
  SOURCES cnn.cpp detector.cpp linear_svm.cpp nodes.cpp train.cpp
  PUBLIC ibrflow::core ibrflow::data ibrflow_cad_database opencv_core
  PRIVATE ibrflow_scene_synthetic opencv_imgcodecs opencv_imgproc TBB::tbb torch)
