# ibrflow-editor: GLFW window + Dear ImGui (Debian's libimgui.a holds the GLFW
# and OpenGL3 backends), canvas drawn with ImGui draw lists.
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
add_executable(ibrflow-editor
  main.cpp
  app.cpp
  canvas.cpp
  canvas_cache.cpp
  ibr_view.cpp
  inspector.cpp
  palette.cpp
  preview.cpp
  script.cpp
  window.cpp
)
# The embedded IBR viewer draws with the selective renderers and the
# viewer's fly camera (nodes may not know the editor; the editor uses them).
target_link_libraries(ibrflow-editor PRIVATE ibrflow_editor_model ibrflow_editor_preview
  ibrflow_render_ibr ibrflow_viewer
  PkgConfig::IMGUI PkgConfig::STB glfw OpenGL::OpenGL CLI11::CLI11 spdlog::spdlog ${CMAKE_DL_LIBS})
install(TARGETS ibrflow-editor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
