# ibrflow::gl: headless OpenGL 4.5 core through EGL (surfaceless Mesa, or an
# EGL device on GPU machines), shader programs, framebuffers and readback into
# plain buffers. Knows nothing of IBR and does not depend on OpenCV.
#
# Static with hidden symbols like ibrflow::data, so each plugin that renders
# carries its own copy and exports nothing but its entry point. The price: a
# process with two rendering plugins has two render threads (one each).
add_library(ibrflow_gl STATIC
  src/check.cpp
  src/context.cpp
  src/framebuffer.cpp
  src/objects.cpp
  src/program.cpp
  src/render_thread.cpp
  src/timer.cpp
)
add_library(ibrflow::gl ALIAS ibrflow_gl)
target_include_directories(ibrflow_gl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ibrflow_gl PUBLIC OpenGL::OpenGL PRIVATE OpenGL::EGL Threads::Threads)
set_target_properties(ibrflow_gl PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
