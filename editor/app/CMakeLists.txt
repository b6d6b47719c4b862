# ibrflow-editor: GLFW window + Dear ImGui (Debian's libimgui.a holds the GLFW
# and OpenGL3 backends), canvas drawn with ImGui draw lists.
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
add_executable(ibrflow-editor
  main.cpp
  app.cpp
  canvas.cpp
  inspector.cpp
  palette.cpp
  preview.cpp
  script.cpp
  window.cpp
)
target_link_libraries(ibrflow-editor PRIVATE ibrflow_editor_model ibrflow_editor_preview
  PkgConfig::IMGUI PkgConfig::STB glfw OpenGL::OpenGL CLI11::CLI11 spdlog::spdlog ${CMAKE_DL_LIBS})
install(TARGETS ibrflow-editor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
