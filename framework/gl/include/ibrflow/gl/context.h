// Headless OpenGL contexts through EGL: no window, no X server, no GPU needed
// (Mesa's llvmpipe renders on the CPU). Render into your own Framebuffer.
//
// A context is current on at most one thread at a time and GL calls only go
// to the context current on the calling thread, so code that runs on pool
// threads (node run() on TBB) should send its GL work to a RenderThread
// (render_thread.h) instead of making a context current itself.
#pragma once

#include "ibrflow/gl/gl.h"

#include <string>

namespace ibrflow::gl {

enum class Backend {
  // A hardware EGL device (EGL_EXT_platform_device, e.g. NVIDIA) when one
  // exists, else Mesa's surfaceless platform (GPU render node or llvmpipe),
  // else any EGL device, else the default display.
  Auto,
  Surfaceless,  // EGL_MESA_platform_surfaceless only
  Device,       // EGL_EXT_platform_device only (first device that works)
};

struct ContextOptions {
  int major = 4, minor = 5;  // core profile; older versions are refused
  Backend backend = Backend::Auto;
  bool debug = false;  // EGL_CONTEXT_OPENGL_DEBUG
};

struct ContextInfo {
  std::string platform;  // "surfaceless", "device (hardware)", "default display"...
  std::string egl_version, egl_vendor;
  std::string gl_version, gl_renderer, gl_vendor, glsl_version;
  int max_renderbuffer_size = 0;
  int max_texture_size = 0;
  std::string summary() const;  // one line for logs
};

class Context {
 public:
  // Creates a context and checks its version; throws GlError saying what was
  // tried on which platform and why each failed.
  static Context create(const ContextOptions& options = {});

  Context() = default;
  Context(Context&& o) noexcept;
  Context& operator=(Context&& o) noexcept;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  // Releases it if current on this thread; it must not be current elsewhere.
  ~Context();

  bool valid() const { return context_ != nullptr; }
  // Makes it current on the calling thread (without a surface: draw into an
  // FBO); throws GlError.
  void make_current();
  // Makes no context current on the calling thread.
  void release();
  bool is_current() const;
  const ContextInfo& info() const { return info_; }

 private:
  void destroy() noexcept;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  ContextInfo info_;
};

}  // namespace ibrflow::gl
