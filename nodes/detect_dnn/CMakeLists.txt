# ibr.detect.dnn: a user's pretrained detector (Darknet YOLO or an ONNX YOLO
# export) run by OpenCV DNN on the CPU. Registered by plugins/objects.
# The root find_package does not ask for dnn; ask here so a missing
# libopencv-dnn-dev fails at configure time, not at link time.
find_package(OpenCV 4.6 REQUIRED COMPONENTS dnn)
ibrflow_add_node_family(ibrflow_detect_dnn
  SOURCES decode.cpp dnn.cpp model.cpp nodes.cpp
  PUBLIC ibrflow::core ibrflow::data
  PRIVATE opencv_dnn opencv_imgproc opencv_imgcodecs)
