# ibrflow-editor: GLFW window + Dear ImGui (Debian's libimgui.a holds the GLFW
# and OpenGL3 backends), canvas drawn with ImGui draw lists.
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
add_executable(ibrflow-editor
  main.cpp
  app.cpp
  canvas.cpp
  canvas_cache.cpp
  canvas_draw.cpp
  canvas_links.cpp
  inspector.cpp
  palette.cpp
  preview.cpp
  script.cpp
  thumbnails.cpp
  view_panel.cpp
  window.cpp
)
# Only the framework and the data layer (ibrflow::data: artifact forms, stats):
# node views come from the plugins, through the registry.
target_link_libraries(ibrflow-editor PRIVATE ibrflow_editor_model ibrflow_editor_preview ibrflow::view ibrflow::data
  PkgConfig::IMGUI PkgConfig::STB glfw OpenGL::OpenGL CLI11::CLI11 spdlog::spdlog ${CMAKE_DL_LIBS})
install(TARGETS ibrflow-editor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
