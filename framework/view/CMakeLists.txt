# ibrflow::view: what hosts of node views share (ibrflow/view.h): the camera
# controller and key bindings, camera paths, and resolving a graph node's
# inputs. No window system: the editor links it, and so does the window.
add_library(ibrflow_view STATIC
  src/camera_path.cpp
  src/controller.cpp
  src/sources.cpp
)
add_library(ibrflow::view ALIAS ibrflow_view)
target_include_directories(ibrflow_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_view PUBLIC ibrflow::core PRIVATE Eigen3::Eigen)
set_target_properties(ibrflow_view PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# `ibrflow view`: the window, a module (view.so) beside the plugins so that
# the CLI and batch plugins never need GLFW.
find_package(glfw3 3.3 QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(VIEW_STB QUIET IMPORTED_TARGET stb)
endif()
if(glfw3_FOUND AND VIEW_STB_FOUND)
  ibrflow_add_plugin(plugin_view OUTPUT_NAME view SOURCES window/command.cpp window/window.cpp
    LINK ibrflow::view ibrflow::gl glfw PkgConfig::VIEW_STB ${CMAKE_DL_LIBS})
else()
  message(WARNING "ibrflow view: GLFW or stb not found (libglfw3-dev, libstb-dev); building without the window")
endif()

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
