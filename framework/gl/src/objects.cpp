#include "ibrflow/gl/objects.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace ibrflow::gl {

void Object::reset() noexcept {
  if (!id_) return;
  switch (kind_) {
    case ObjectKind::Buffer:
      glDeleteBuffers(1, &id_);
      break;
    case ObjectKind::VertexArray:
      glDeleteVertexArrays(1, &id_);
      break;
    case ObjectKind::Texture:
      glDeleteTextures(1, &id_);
      break;
    case ObjectKind::Framebuffer:
      glDeleteFramebuffers(1, &id_);
      break;
    case ObjectKind::Shader:
      glDeleteShader(id_);
      break;
    case ObjectKind::Program:
      glDeleteProgram(id_);
      break;
  }
  id_ = 0;
}

Object make_buffer(const void* data, std::size_t bytes, GLbitfield flags) {
  GLuint id = 0;
  glCreateBuffers(1, &id);
  Object o(ObjectKind::Buffer, id);
  // Zero-sized storage is an error in GL; an empty mesh still gets a buffer.
  glNamedBufferStorage(id, static_cast<GLsizeiptr>(bytes ? bytes : 1), bytes ? data : nullptr, flags);
  check("creating a buffer");
  return o;
}

Object make_vertex_array() {
  GLuint id = 0;
  glCreateVertexArrays(1, &id);
  check("creating a vertex array");
  return Object(ObjectKind::VertexArray, id);
}

void vertex_attrib(GLuint vao, GLuint location, GLint components, GLenum type, std::size_t offset) {
  glEnableVertexArrayAttrib(vao, location);
  const auto rel = static_cast<GLuint>(offset);
  switch (type) {
    case GL_BYTE:
    case GL_UNSIGNED_BYTE:
    case GL_SHORT:
    case GL_UNSIGNED_SHORT:
    case GL_INT:
    case GL_UNSIGNED_INT:
      glVertexArrayAttribIFormat(vao, location, components, type, rel);
      break;
    default:
      glVertexArrayAttribFormat(vao, location, components, type, GL_FALSE, rel);
  }
  glVertexArrayAttribBinding(vao, location, 0);
}

Object make_texture(const TextureSpec& s, const void* data) {
  GLint max = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max);
  if (s.width < 1 || s.height < 1 || s.width > max || s.height > max)
    throw GlError("texture of " + std::to_string(s.width) + "x" + std::to_string(s.height) + " is outside 1.." +
                  std::to_string(max) + " (GL_MAX_TEXTURE_SIZE)");
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &id);
  Object o(ObjectKind::Texture, id);
  const int levels = s.mipmaps ? 1 + static_cast<int>(std::floor(std::log2(std::max(s.width, s.height)))) : 1;
  glTextureStorage2D(id, levels, s.internal_format, s.width, s.height);
  if (data) {
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(id, 0, 0, 0, s.width, s.height, s.format, s.type, data);
  }
  if (s.mipmaps) glGenerateTextureMipmap(id);
  glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, s.mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
  glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  const GLint wrap = s.repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
  glTextureParameteri(id, GL_TEXTURE_WRAP_S, wrap);
  glTextureParameteri(id, GL_TEXTURE_WRAP_T, wrap);
  if (s.anisotropy > 1 &&
      (has_extension("GL_ARB_texture_filter_anisotropic") || has_extension("GL_EXT_texture_filter_anisotropic"))) {
    GLfloat max_aniso = 1;
    glGetFloatv(GL_MAX_TEXTURE_MAX_ANISOTROPY, &max_aniso);
    glTextureParameterf(id, GL_TEXTURE_MAX_ANISOTROPY, std::min(s.anisotropy, max_aniso));
  }
  check("creating a texture");
  return o;
}

}  // namespace ibrflow::gl
