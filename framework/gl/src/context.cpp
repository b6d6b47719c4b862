#include "ibrflow/gl/context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <utility>
#include <vector>

namespace ibrflow::gl {
namespace {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE:
      return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP:
      return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW:
      return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    default:
      return "EGL error " + std::to_string(e);
  }
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

std::string str(const char* s) { return s ? s : ""; }
std::string gl_str(GLenum name) { return str(reinterpret_cast<const char*>(glGetString(name))); }

struct Candidate {
  std::string platform;
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string skipped;  // why no display could be had, when display is none
};

// The displays worth trying, best first.
std::vector<Candidate> candidates(Backend backend) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::vector<Candidate> hw, sw, out;
  auto get_platform = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!get_platform) {
    out.push_back({"platform displays", EGL_NO_DISPLAY,
                   "eglGetPlatformDisplayEXT is missing (EGL client extensions: '" + str(client) + "')"});
  }
  if (get_platform && backend != Backend::Surfaceless) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint n = 0;
    if (has_extension(client, "EGL_EXT_platform_device") && query_devices && device_string &&
        query_devices(0, nullptr, &n) && n > 0) {
      std::vector<EGLDeviceEXT> devs(static_cast<std::size_t>(n));
      query_devices(n, devs.data(), &n);
      for (EGLint i = 0; i < n; ++i) {
        const char* ext = device_string(devs[static_cast<std::size_t>(i)], EGL_EXTENSIONS);
        const bool software = has_extension(ext, "EGL_MESA_device_software");
        Candidate c{"device " + std::to_string(i) + (software ? " (software)" : " (hardware)"),
                    get_platform(EGL_PLATFORM_DEVICE_EXT, devs[static_cast<std::size_t>(i)], nullptr),
                    {}};
        if (c.display == EGL_NO_DISPLAY) c.skipped = egl_error_name(eglGetError());
        (software ? sw : hw).push_back(std::move(c));
      }
    } else if (backend == Backend::Device) {
      out.push_back({"device", EGL_NO_DISPLAY, "no EGL devices (EGL_EXT_platform_device)"});
    }
  }
  if (backend != Backend::Surfaceless) out.insert(out.end(), hw.begin(), hw.end());
  if (get_platform && backend != Backend::Device) {
    if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
      Candidate c{"surfaceless", get_platform(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), {}};
      if (c.display == EGL_NO_DISPLAY) c.skipped = egl_error_name(eglGetError());
      out.push_back(std::move(c));
    } else {
      out.push_back({"surfaceless", EGL_NO_DISPLAY,
                     "EGL_MESA_platform_surfaceless is not offered (install Mesa's "
                     "libegl-mesa0 and libgl1-mesa-dri)"});
    }
  }
  if (backend != Backend::Surfaceless) out.insert(out.end(), sw.begin(), sw.end());
  if (backend == Backend::Auto) out.push_back({"default display", eglGetDisplay(EGL_DEFAULT_DISPLAY), {}});
  return out;
}

struct Current {  // what was current on this thread, to put it back
  EGLDisplay d = eglGetCurrentDisplay();
  EGLContext c = eglGetCurrentContext();
  EGLSurface draw = eglGetCurrentSurface(EGL_DRAW);
  EGLSurface read = eglGetCurrentSurface(EGL_READ);
  void restore() const {
    if (c != EGL_NO_CONTEXT) eglMakeCurrent(d, draw, read, c);
  }
};

// Tries one display; on success fills ctx/info, else returns why not.
std::string try_display(const Candidate& cand, const ContextOptions& o, EGLContext& ctx, ContextInfo& info) {
  if (cand.display == EGL_NO_DISPLAY) return cand.skipped.empty() ? "no display" : cand.skipped;
  EGLint major = 0, minor = 0;
  // Displays are never terminated: EGL keeps one per platform per process,
  // shared with every other context (and every other copy of this library).
  if (!eglInitialize(cand.display, &major, &minor)) return "eglInitialize failed: " + egl_error_name(eglGetError());
  const char* ext = eglQueryString(cand.display, EGL_EXTENSIONS);
  if (!has_extension(ext, "EGL_KHR_surfaceless_context")) return "EGL_KHR_surfaceless_context is not offered";
  if (!eglBindAPI(EGL_OPENGL_API)) return "eglBindAPI(EGL_OPENGL_API) failed: " + egl_error_name(eglGetError());
  const EGLint cfg_attr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(cand.display, cfg_attr, &cfg, 1, &n) || n < 1) {
    if (!has_extension(ext, "EGL_KHR_no_config_context")) return "no EGL config renders OpenGL (EGL_OPENGL_BIT)";
    cfg = nullptr;  // EGL_NO_CONFIG_KHR
  }
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION,
                             o.major,
                             EGL_CONTEXT_MINOR_VERSION,
                             o.minor,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                             EGL_CONTEXT_OPENGL_DEBUG,
                             o.debug ? EGL_TRUE : EGL_FALSE,
                             EGL_NONE};
  ctx = eglCreateContext(cand.display, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (ctx == EGL_NO_CONTEXT)
    return "no OpenGL " + std::to_string(o.major) + "." + std::to_string(o.minor) +
           " core context: " + egl_error_name(eglGetError());
  const Current prev;
  if (!eglMakeCurrent(cand.display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    const std::string why = egl_error_name(eglGetError());
    eglDestroyContext(cand.display, ctx);
    ctx = EGL_NO_CONTEXT;
    prev.restore();
    return "eglMakeCurrent without a surface failed: " + why;
  }
  info.platform = cand.platform;
  info.egl_version = std::to_string(major) + "." + std::to_string(minor);
  info.egl_vendor = str(eglQueryString(cand.display, EGL_VENDOR));
  info.gl_version = gl_str(GL_VERSION);
  info.gl_renderer = gl_str(GL_RENDERER);
  info.gl_vendor = gl_str(GL_VENDOR);
  info.glsl_version = gl_str(GL_SHADING_LANGUAGE_VERSION);
  GLint gmaj = 0, gmin = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &gmaj);
  glGetIntegerv(GL_MINOR_VERSION, &gmin);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &info.max_renderbuffer_size);
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &info.max_texture_size);
  eglMakeCurrent(cand.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  prev.restore();
  if (gmaj * 100 + gmin < o.major * 100 + o.minor) {
    eglDestroyContext(cand.display, ctx);
    ctx = EGL_NO_CONTEXT;
    return "got OpenGL " + info.gl_version + " (" + info.gl_renderer + "), older than " + std::to_string(o.major) +
           "." + std::to_string(o.minor);
  }
  return {};
}

}  // namespace

std::string ContextInfo::summary() const {
  return "OpenGL " + gl_version + ", renderer '" + gl_renderer + "', vendor '" + gl_vendor + "', GLSL " + glsl_version +
         "; EGL " + egl_version + " (" + egl_vendor + ", " + platform + ")";
}

Context Context::create(const ContextOptions& o) {
  if (o.major < 4 || (o.major == 4 && o.minor < 5))
    throw GlError("OpenGL context: version " + std::to_string(o.major) + "." + std::to_string(o.minor) +
                  " asked, ibrflow::gl needs at least 4.5 core");
  std::string why;
  for (const Candidate& c : candidates(o.backend)) {
    EGLContext ctx = EGL_NO_CONTEXT;
    ContextInfo info;
    const std::string err = try_display(c, o, ctx, info);
    if (err.empty()) {
      Context out;
      out.display_ = c.display;
      out.context_ = ctx;
      out.info_ = std::move(info);
      return out;
    }
    why += "\n  " + c.platform + ": " + err;
  }
  throw GlError(
      "cannot create a headless OpenGL " + std::to_string(o.major) + "." + std::to_string(o.minor) +
      " core context through EGL; tried:" + (why.empty() ? std::string("\n  nothing (no EGL platform offered)") : why));
}

Context::Context(Context&& o) noexcept
    : display_(std::exchange(o.display_, nullptr)),
      context_(std::exchange(o.context_, nullptr)),
      info_(std::move(o.info_)) {}

Context& Context::operator=(Context&& o) noexcept {
  if (this != &o) {
    destroy();
    display_ = std::exchange(o.display_, nullptr);
    context_ = std::exchange(o.context_, nullptr);
    info_ = std::move(o.info_);
  }
  return *this;
}

Context::~Context() { destroy(); }

void Context::destroy() noexcept {
  if (!context_) return;
  if (is_current()) release();
  eglDestroyContext(display_, context_);
  context_ = nullptr;
}

void Context::make_current() {
  if (!context_) throw GlError("make_current on an empty gl::Context");
  if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
    throw GlError("eglMakeCurrent failed: " + egl_error_name(eglGetError()) +
                  " (is the context current on another thread?)");
}

void Context::release() {
  if (display_) eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

bool Context::is_current() const { return context_ && eglGetCurrentContext() == static_cast<EGLContext>(context_); }

}  // namespace ibrflow::gl
