add_executable(ibrflow_scene_import_tests
  bundler_test.cpp
  castle_test.cpp
  colmap_test.cpp
  command_test.cpp
  errors_test.cpp
  extremes_test.cpp
  nerf_test.cpp
  node_test.cpp
  synth.cpp
  undistort_test.cpp
)
# runtime.h (graphs through the real executor) lives with the image family's tests.
target_link_libraries(ibrflow_scene_import_tests PRIVATE ibrflow_scene_import ibrflow_testutil
  GTest::gmock opencv_imgcodecs opencv_imgproc)
target_compile_definitions(ibrflow_scene_import_tests PRIVATE
  IBRFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  IBRFLOW_CLI_BIN="$<TARGET_FILE:ibrflow>")
# The command tests run the binary, which loads scene.so from beside it.
add_dependencies(ibrflow_scene_import_tests ibrflow plugin_scene)
gtest_discover_tests(ibrflow_scene_import_tests TEST_PREFIX "scene_import." DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT 120)

# Bad files refused by name (bounded numbers, FIFOs and
# devices, truncated images, PLY counts). FIFOs a reader would block on are
# unblocked by the tests themselves; the timeout is the last guard.
add_executable(ibrflow_scene_import_hardening_tests hardening_test.cpp synth.cpp)
target_include_directories(ibrflow_scene_import_hardening_tests PRIVATE ${PROJECT_SOURCE_DIR}/nodes/data/src)
target_link_libraries(ibrflow_scene_import_hardening_tests PRIVATE ibrflow_scene_import ibrflow_testutil
  GTest::gmock opencv_imgcodecs)
gtest_discover_tests(ibrflow_scene_import_hardening_tests TEST_PREFIX "hardening.scene_import."
  DISCOVERY_TIMEOUT 30 PROPERTIES LABELS hardening TIMEOUT 60)
