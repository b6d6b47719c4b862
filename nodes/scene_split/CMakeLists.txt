# Leave-views-out split of a scene (benchmarks). Registered by plugins/scene.
add_library(ibrflow_scene_split STATIC nodes.cpp split.cpp)
target_include_directories(ibrflow_scene_split PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_scene_split PUBLIC ibrflow::core ibrflow::data)
set_target_properties(ibrflow_scene_split PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
