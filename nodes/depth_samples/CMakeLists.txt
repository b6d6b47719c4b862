# ibr.depth.samples: MVS points and mesh depth per superpixel (selective IBR,
# thesis ch. 3). Registered by plugins/selective.
add_library(ibrflow_depth_samples_nodes STATIC
  depth_samples.cpp
  nodes.cpp
  rasterize.cpp
)
target_include_directories(ibrflow_depth_samples_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# segment_slic for the shared per-view batching helper.
target_link_libraries(ibrflow_depth_samples_nodes
  PUBLIC ibrflow::core ibrflow::data ibrflow_segment_slic_nodes opencv_core TBB::tbb
  PRIVATE spdlog::spdlog)
set_target_properties(ibrflow_depth_samples_nodes PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
