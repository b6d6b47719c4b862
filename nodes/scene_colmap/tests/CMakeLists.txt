add_executable(ibrflow_scene_colmap_tests colmap_test.cpp)
target_link_libraries(ibrflow_scene_colmap_tests PRIVATE ibrflow_scene_colmap ibrflow::data
  ibrflow_testutil opencv_imgcodecs)
target_compile_definitions(ibrflow_scene_colmap_tests PRIVATE
  IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
# COLMAP on the castle takes about a minute of CPU.
gtest_discover_tests(ibrflow_scene_colmap_tests TEST_PREFIX "scene_colmap." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 900 COST 40)
