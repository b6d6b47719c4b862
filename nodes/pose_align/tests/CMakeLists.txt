add_executable(ibrflow_pose_align_tests raster_test.cpp align_test.cpp)
target_link_libraries(ibrflow_pose_align_tests PRIVATE ibrflow_pose_align ibrflow_cad_database ibrflow_cad_retrieve
  ibrflow_scene_assets ibrflow_testutil opencv_imgcodecs opencv_imgproc)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_pose_align_tests TEST_PREFIX "pose_align." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
