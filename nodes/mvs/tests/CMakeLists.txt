add_executable(ibrflow_mvs_tests patchmatch_test.cpp fuse_test.cpp node_test.cpp)
target_link_libraries(ibrflow_mvs_tests PRIVATE ibrflow_mvs ibrflow_scene_synthetic ibrflow_testutil
  opencv_imgproc)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_mvs_tests TEST_PREFIX "mvs." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 COST 30)
