add_executable(ibrflow_eval_tests
  encode_test.cpp
  frame_metrics_test.cpp
  nodes_test.cpp
  pareto_test.cpp
  report_test.cpp
)
# preprocess_source.h: expect_documented, shared by the node families' tests.
target_link_libraries(ibrflow_eval_tests PRIVATE ibrflow_eval ibrflow_scene_synthetic
  ibrflow_image ibrflow_testutil opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(ibrflow_eval_tests TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30)
