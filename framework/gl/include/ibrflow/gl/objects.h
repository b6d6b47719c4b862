// Owning handles of GL objects (delete on destruction, move-only) and the
// few ways ibrflow creates them (DSA, GL 4.5). Destroy them on the thread
// whose context made them.
#pragma once

#include "ibrflow/gl/gl.h"

#include <cstddef>
#include <utility>

namespace ibrflow::gl {

enum class ObjectKind { Buffer, VertexArray, Texture, Framebuffer, Shader, Program };

// A GL name plus its kind; deletes it with the matching glDelete*.
class Object {
 public:
  Object() = default;
  Object(ObjectKind kind, GLuint id) : kind_(kind), id_(id) {}
  Object(Object&& o) noexcept : kind_(o.kind_), id_(std::exchange(o.id_, 0)) {}
  Object& operator=(Object&& o) noexcept {
    if (this != &o) {
      reset();
      kind_ = o.kind_;
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  Object(const Object&) = delete;
  Object& operator=(const Object&) = delete;
  ~Object() { reset(); }

  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() noexcept;

 private:
  ObjectKind kind_ = ObjectKind::Buffer;
  GLuint id_ = 0;
};

// Immutable storage holding `bytes` of `data` (nullptr: uninitialised).
Object make_buffer(const void* data, std::size_t bytes, GLbitfield flags = 0);
Object make_vertex_array();
// Attribute `location` of `vao` reads `components` values of `type` at
// `offset` in vertex buffer binding 0; integer types reach the shader as
// integers (ivec), not converted to float.
void vertex_attrib(GLuint vao, GLuint location, GLint components, GLenum type, std::size_t offset);

struct TextureSpec {
  int width = 0, height = 0;
  GLenum internal_format = GL_SRGB8_ALPHA8;  // GL_SRGB8_ALPHA8 decodes to linear when sampled
  GLenum format = GL_RGBA;                   // of `data`
  GLenum type = GL_UNSIGNED_BYTE;
  bool mipmaps = true;   // trilinear minification; else linear
  bool repeat = true;    // else clamp to edge
  float anisotropy = 1;  // > 1: anisotropic filtering where the GL offers it
};
// A 2D texture filled from tightly packed rows (row 0 = texture v = 0).
// Throws GlError when the size exceeds GL_MAX_TEXTURE_SIZE.
Object make_texture(const TextureSpec& spec, const void* data);

}  // namespace ibrflow::gl
