add_executable(ibrflow_pose_initial_tests pose_test.cpp chain_test.cpp)
target_link_libraries(ibrflow_pose_initial_tests PRIVATE ibrflow_pose_initial ibrflow_cad_retrieve ibrflow_cad_database
  ibrflow_detect_multiview ibrflow_scene_assets ibrflow_testutil opencv_imgcodecs opencv_imgproc)
# The street-1 diagnostic skips when the shared data is absent.
target_compile_definitions(ibrflow_pose_initial_tests PRIVATE IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(ibrflow_pose_initial_tests TEST_PREFIX "pose_initial." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 COST 60)
