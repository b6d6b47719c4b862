add_executable(ibrflow_mesh_morph_tests arap_test.cpp morph_test.cpp)
target_link_libraries(ibrflow_mesh_morph_tests PRIVATE ibrflow_mesh_morph ibrflow_cad_database ibrflow_scene_assets
  ibrflow_testutil opencv_imgcodecs opencv_imgproc)
# The street renders on llvmpipe.
gtest_discover_tests(ibrflow_mesh_morph_tests TEST_PREFIX "mesh_morph." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
