add_executable(ibrflow_color_harmonize_tests harmonize_test.cpp)
target_link_libraries(ibrflow_color_harmonize_tests PRIVATE ibrflow_color_harmonize ibrflow_scene_synthetic
  ibrflow_testutil opencv_imgproc)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_color_harmonize_tests TEST_PREFIX "color_harmonize." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
