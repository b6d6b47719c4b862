# The OpenGL renderers of selective IBR (thesis ch. 3): FPLAN, PLAN, SWARP,
# Selective and ULR, as a class for any current GL context and as nodes
# ibr.render.*. Registered by plugins/selective.
add_library(ibrflow_render_ibr STATIC
  gl_util.cpp
  hole_fill.cpp
  nodes.cpp
  patches.cpp
  renderer.cpp
  shaders.cpp
  sources.cpp
  ulr.cpp
  views.cpp
)
target_include_directories(ibrflow_render_ibr PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_render_ibr
  PUBLIC ibrflow::core ibrflow::data ibrflow::gl ibrflow_warp opencv_core Eigen3::Eigen
  PRIVATE TBB::tbb)
set_target_properties(ibrflow_render_ibr PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
