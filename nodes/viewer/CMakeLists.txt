# `ibrflow view`: the interactive window around the render_ibr renderers.
# Registered as a plugin command by plugins/selective.
find_package(glfw3 REQUIRED)
add_library(ibrflow_viewer STATIC
  command.cpp
  fly_camera.cpp
  graph_sources.cpp
  window.cpp
)
target_include_directories(ibrflow_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_viewer
  PUBLIC ibrflow::core ibrflow::data Eigen3::Eigen
  PRIVATE ibrflow_render_ibr glfw opencv_imgcodecs opencv_imgproc ${CMAKE_DL_LIBS})
set_target_properties(ibrflow_viewer PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
