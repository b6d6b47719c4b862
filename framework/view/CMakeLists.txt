# ibrflow::view: what interactive and recorded views of node results share
# beyond ibrflow/view.h, knowing nothing of IBR: camera paths (keyframes,
# interpolation, JSON).
add_library(ibrflow_view STATIC
  src/camera_path.cpp
)
add_library(ibrflow::view ALIAS ibrflow_view)
target_include_directories(ibrflow_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_view PUBLIC ibrflow::core PRIVATE Eigen3::Eigen)
set_target_properties(ibrflow_view PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
