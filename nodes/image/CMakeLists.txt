# Image nodes: procedural test pattern, blur, resize, PSNR/SSIM. Reused by the
# evaluation nodes, registered by plugins/image.
add_library(ibrflow_image_nodes STATIC
  filters.cpp
  nodes.cpp
  pattern.cpp
  quality.cpp
)
target_include_directories(ibrflow_image_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_image_nodes
  PUBLIC ibrflow::core ibrflow::data opencv_core
  PRIVATE opencv_imgproc opencv_quality)
set_target_properties(ibrflow_image_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
