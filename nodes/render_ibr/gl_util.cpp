// Small GL helpers of the renderers: textures with framebuffers, camera
// uniforms, the full-screen triangle.
#include "internal.h"

#include "ibrflow/gl/gl.h"

#include <string>

namespace ibrflow::render_ibr::detail {

void set_sampling(GLuint texture, GLenum filter) {
  glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, static_cast<GLint>(filter));
  glTextureParameteri(texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

gl::Object make_texture_2d(int width, int height, GLenum internal_format, GLenum filter) {
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &id);
  gl::Object o(gl::ObjectKind::Texture, id);
  glTextureStorage2D(id, 1, internal_format, width, height);
  set_sampling(id, filter);
  gl::check("creating a render texture");
  return o;
}

gl::Object make_texture_array(int width, int height, int layers, GLenum internal_format, GLenum filter) {
  GLint max_layers = 0;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  if (layers < 1 || layers > max_layers)
    throw gl::GlError("texture array of " + std::to_string(layers) + " layers; this GL allows 1.." +
                      std::to_string(max_layers) + " (GL_MAX_ARRAY_TEXTURE_LAYERS)");
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &id);
  gl::Object o(gl::ObjectKind::Texture, id);
  glTextureStorage3D(id, 1, internal_format, width, height, layers);
  set_sampling(id, filter);
  gl::check("creating a texture array");
  return o;
}

gl::Object make_framebuffer() {
  GLuint id = 0;
  glCreateFramebuffers(1, &id);
  return gl::Object(gl::ObjectKind::Framebuffer, id);
}

void check_framebuffer(GLuint fbo, const char* what) {
  const GLenum st = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE)
    throw gl::GlError(std::string(what) + ": framebuffer incomplete (status 0x" + std::to_string(st) + ")");
}

Target make_target(int width, int height, GLenum internal_format, GLenum filter) {
  Target t;
  t.width = width;
  t.height = height;
  t.texture = make_texture_2d(width, height, internal_format, filter);
  t.fbo = make_framebuffer();
  glNamedFramebufferTexture(t.fbo.id(), GL_COLOR_ATTACHMENT0, t.texture.id(), 0);
  const GLenum buf = GL_COLOR_ATTACHMENT0;
  glNamedFramebufferDrawBuffers(t.fbo.id(), 1, &buf);
  check_framebuffer(t.fbo.id(), "render target");
  return t;
}

void Target::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo.id());
  glViewport(0, 0, width, height);
}

std::array<float, 16> world_to_camera(const data::Camera& c) {
  std::array<float, 16> m{};
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) m[static_cast<std::size_t>(k * 4 + r)] = static_cast<float>(c.R(r, k));
    m[static_cast<std::size_t>(12 + r)] = static_cast<float>(c.t[r]);
  }
  m[15] = 1;
  return m;
}

void set_camera(const gl::Program& p, const data::Camera& c, float near_plane) {
  const float intr[4] = {static_cast<float>(c.fx), static_cast<float>(c.fy), static_cast<float>(c.cx),
                         static_cast<float>(c.cy)};
  const float size[2] = {static_cast<float>(c.width), static_cast<float>(c.height)};
  float c2w[9];
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c2w[r * 3 + k] = static_cast<float>(c.R(r, k));  // R^T column-major
  const Eigen::Vector3d e = c.centre();
  const float eye[3] = {static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z())};
  p.set_vec4("u_intrinsics", intr);
  p.set_vec2("u_size", size);
  p.set("u_near", near_plane);
  p.set_mat3("u_cam_to_world", c2w);
  p.set_vec3("u_eye", eye);
}

void draw_fullscreen(GLuint empty_vao) {
  glBindVertexArray(empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

}  // namespace ibrflow::render_ibr::detail
