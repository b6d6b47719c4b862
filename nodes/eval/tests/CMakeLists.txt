add_executable(ibrflow_eval_tests
  encode_test.cpp
  frame_metrics_test.cpp
  nodes_test.cpp
  pareto_test.cpp
  photo_protocol_test.cpp
  report_objects_test.cpp
  report_test.cpp
)
# preprocess_source.h: expect_documented, shared by the node families' tests.
target_link_libraries(ibrflow_eval_tests PRIVATE ibrflow_eval ibrflow_scene_synthetic
  ibrflow_image ibrflow_testutil opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(ibrflow_eval_tests TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30)

# The photo protocol on the real castle photos through graphs/benchmark_photos.json
# and the built plugins (skipped without ../shared/data/sceaux-castle); label
# castle, so `ctest -LE castle` leaves it out.
add_executable(ibrflow_eval_castle_tests castle_test.cpp)
target_link_libraries(ibrflow_eval_castle_tests PRIVATE ibrflow::data ibrflow_testutil)
target_compile_definitions(ibrflow_eval_castle_tests PRIVATE
  IBRFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  IBRFLOW_PLUGIN_DIR="${IBRFLOW_PLUGIN_OUTPUT_DIR}")
add_dependencies(ibrflow_eval_castle_tests ibrflow_plugins)
gtest_discover_tests(ibrflow_eval_castle_tests TEST_PREFIX "eval." DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS castle TIMEOUT 300)
