# ibrflow::data: readers and writers of the on-disk artifact forms that nodes
# share (ImageSet, Metrics, Value, Scene, synthetic ground truth, .npy arrays).
# Static and hidden, so every plugin that links it exports nothing but its entry point.
add_library(ibrflow_data STATIC
  src/artifact_json.cpp
  src/image_set.cpp
  src/labels.cpp
  src/mesh_refs.cpp
  src/metrics.cpp
  src/npy.cpp
  src/ply.cpp
  src/renders.cpp
  src/scene.cpp
  src/superpixels.cpp
  src/truth.cpp
)
add_library(ibrflow::data ALIAS ibrflow_data)
target_include_directories(ibrflow_data PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_data PUBLIC ibrflow::core opencv_core Eigen3::Eigen PRIVATE opencv_imgcodecs)
set_target_properties(ibrflow_data PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
