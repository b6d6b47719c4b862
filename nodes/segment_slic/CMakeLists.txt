# ibr.segment.slic: SLIC oversegmentation with superpixel features (selective
# IBR, thesis ch. 3). Registered by plugins/selective.
add_library(ibrflow_segment_slic_nodes STATIC
  nodes.cpp
  slic.cpp
)
target_include_directories(ibrflow_segment_slic_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_segment_slic_nodes
  PUBLIC ibrflow::core ibrflow::data opencv_core TBB::tbb
  PRIVATE opencv_imgproc opencv_ximgproc spdlog::spdlog)
set_target_properties(ibrflow_segment_slic_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
