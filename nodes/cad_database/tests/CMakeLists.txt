add_executable(ibrflow_cad_database_tests database_test.cpp hog_test.cpp)
target_link_libraries(ibrflow_cad_database_tests PRIVATE ibrflow_cad_database ibrflow_testutil
  opencv_imgcodecs opencv_imgproc)
target_compile_definitions(ibrflow_cad_database_tests PRIVATE
  IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
# Rendering runs on llvmpipe in CI.
gtest_discover_tests(ibrflow_cad_database_tests TEST_PREFIX "cad_database." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)
