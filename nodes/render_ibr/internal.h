// Pieces of the renderer shared by its .cpp files (not installed).
#pragma once

#include "ibrflow/gl/objects.h"
#include "ibrflow/gl/program.h"
#include "ibrflow/render_ibr/renderer.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace ibrflow::render_ibr::detail {

// Maximum views blended per frame (array sizes in the shaders).
inline constexpr int kMaxViews = 16;

// One vertex of a superpixel patch as uploaded: target camera-space point,
// homogeneous source pixel, blend weight, superpixel id.
struct DrawVertex {
  float target[3];
  float source[3];
  float weight;
  std::int32_t superpixel;
  std::int32_t method;  // warp::Method, for the label overlay
};

struct ViewPatches {
  std::vector<DrawVertex> vertices;  // triangles, superpixel by superpixel
  long patches = 0, skipped = 0;
  std::array<long, warp::kMethods> by_method{};
};

// The patches of every superpixel of one source view in the novel camera,
// each with its method (Selective: its label; none skips it), in parallel
// over superpixels (TBB). `swarp` is the view's systems (SWARP/Selective).
ViewPatches build_patches(const SourceInput& src, const std::vector<warp::SwarpSystem>* swarp, RenderMethod method,
                          const data::Camera& novel, const RenderOptions& o);

// The warp method of superpixel s under a render method; nullopt skips it.
std::optional<warp::Method> method_of(const SourceInput& src, int s, RenderMethod method);

// Blend weight of a superpixel (before the per-pixel angle weight); 0 skips it.
double superpixel_weight(const SourceInput& src, int s, RenderMethod method, const RenderOptions& o);

// A single-level texture with a framebuffer drawing into it.
struct Target {
  gl::Object texture, fbo;
  int width = 0, height = 0;
  void bind() const;
};
// Min and mag filter `filter` (GL_NEAREST or GL_LINEAR), edges clamped.
void set_sampling(GLuint texture, GLenum filter);
// `filter` GL_NEAREST or GL_LINEAR, edges clamped.
Target make_target(int width, int height, GLenum internal_format, GLenum filter = GL_NEAREST);
gl::Object make_texture_2d(int width, int height, GLenum internal_format, GLenum filter);
gl::Object make_texture_array(int width, int height, int layers, GLenum internal_format, GLenum filter);
gl::Object make_framebuffer();
// Throws gl::GlError when the bound draw framebuffer is incomplete.
void check_framebuffer(GLuint fbo, const char* what);

// Novel-camera projection uniforms (u_intrinsics, u_size, u_near) and the
// camera-to-world frame (u_cam_to_world, u_eye).
void set_camera(const gl::Program& p, const data::Camera& c, float near_plane);
// Column-major 4x4 of x_c = R x_w + t.
std::array<float, 16> world_to_camera(const data::Camera& c);

// Full-screen triangle (the bound program does the work).
void draw_fullscreen(GLuint empty_vao);

// Membrane (Laplace) hole filling on a pyramid (SIBR's PoissonRenderer with
// a coverage channel instead of black-pixel tests): constrained texels are
// those with alpha > 0.5; the result keeps alpha as the input coverage.
class HoleFiller {
 public:
  HoleFiller();
  // Fills `input` (RGBA32F, width x height); result() holds the filled image.
  void run(GLuint input, int width, int height, GLuint empty_vao);
  GLuint result() const;

 private:
  struct Level {
    Target constraint, a, b;
  };
  void resize(int width, int height);
  gl::Program restrict_, interp_, jacobi_;
  std::vector<Level> levels_;
  GLuint result_ = 0;
  int width_ = 0, height_ = 0;
};

// ULR (Buehler 2001 as SIBR's ulr_v3, per pixel) over all source views.
class UlrPass {
 public:
  // Uploads the cameras and each source view's own depth map of the proxy:
  // the mesh rendered into it, or its superpixels' fronto-parallel depths.
  UlrPass(const std::vector<SourceInput>& sources, const data::TriMesh* mesh, Proxy proxy, float near_plane,
          GLuint empty_vao);
  ~UlrPass();
  bool uses_mesh() const;
  // Binds and clears the novel view's proxy target (attachment 1 = camera Z,
  // front-most by the depth test); the caller draws superpixel patches into
  // it, or calls draw_mesh_proxy.
  void begin_proxy(int width, int height);
  void draw_mesh_proxy(const data::Camera& novel);
  // The per-pixel blend into `out` (RGBA32F, alpha = coverage).
  void blend(const data::Camera& novel, GLuint images, const Target& out, const RenderOptions& o);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ibrflow::render_ibr::detail
