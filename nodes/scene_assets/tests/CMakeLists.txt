add_executable(ibrflow_assets_tests assets_test.cpp)
target_link_libraries(ibrflow_assets_tests PRIVATE ibrflow_scene_assets ibrflow_testutil
  opencv_imgcodecs opencv_imgproc)
# The street-1 test skips when the shared data is absent.
target_compile_definitions(ibrflow_assets_tests PRIVATE
  IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
# Rendering runs on llvmpipe in CI: give discovery and the tests room.
gtest_discover_tests(ibrflow_assets_tests TEST_PREFIX "assets." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
