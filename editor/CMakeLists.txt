# ibrflow-editor: the visual graph editor, a client of the framework only.
# model/ is a window-free library (tested by tests/); app/ is the GLFW + ImGui program.
add_subdirectory(model)
find_package(glfw3 3.3 QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
  pkg_check_modules(STB QUIET IMPORTED_TARGET stb)
endif()
if(glfw3_FOUND AND IMGUI_FOUND AND STB_FOUND)
  add_subdirectory(app)
else()
  message(WARNING "ibrflow-editor: GLFW, Dear ImGui or stb not found (libglfw3-dev, libimgui-dev); "
                  "building only the editor model library")
endif()
if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
