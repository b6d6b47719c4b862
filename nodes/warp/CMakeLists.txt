# How superpixels of a source view move into a target camera (thesis 3.3):
# FPLAN, PLAN and SWARP on the CPU, in double precision. A library for the
# labelling and rendering node families; it registers no node itself.
add_library(ibrflow_warp STATIC
  source_view.cpp
  swarp_system.cpp
  superpixel_map.cpp
)
target_include_directories(ibrflow_warp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_warp PUBLIC ibrflow::data opencv_core Eigen3::Eigen PRIVATE TBB::tbb)
set_target_properties(ibrflow_warp PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
