add_executable(ibrflow_eval_tests
  encode_test.cpp
  frame_metrics_test.cpp
  pareto_test.cpp
)
target_link_libraries(ibrflow_eval_tests PRIVATE ibrflow_eval_nodes ibrflow_synthetic_nodes
  ibrflow_image_nodes ibrflow_testutil opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(ibrflow_eval_tests TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30)
