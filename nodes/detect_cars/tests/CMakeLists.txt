add_executable(ibrflow_detect_cars_tests cnn_test.cpp detector_test.cpp svm_test.cpp train_test.cpp)
target_link_libraries(ibrflow_detect_cars_tests PRIVATE ibrflow_detect_cars ibrflow_cad_database ibrflow_scene_assets
  ibrflow_testutil opencv_imgcodecs opencv_imgproc torch)
# Training renders streets and the database on llvmpipe in CI.
gtest_discover_tests(ibrflow_detect_cars_tests TEST_PREFIX "detect_cars." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600 COST 60)
