# The editor's model: document + undo history, link checks, clipboard, files,
# background runs. No window or GL: unit-tested on its own.
add_library(ibrflow_editor_model STATIC
  src/document.cpp
  src/files.cpp
  src/run_controller.cpp
  src/stroke_editor.cpp
)
target_include_directories(ibrflow_editor_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_editor_model PUBLIC ibrflow::core Threads::Threads)

# Decoding of artifacts for the preview panel (OpenCV + ibrflow::data readers).
add_library(ibrflow_editor_preview STATIC src/preview_data.cpp)
target_include_directories(ibrflow_editor_preview PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_editor_preview PUBLIC ibrflow::core PRIVATE ibrflow::data opencv_imgcodecs opencv_imgproc)
