#include "ibrflow/gl/framebuffer.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace ibrflow::gl {
namespace {

struct FormatInfo {
  GLenum internal, format, type;
  int channels;
  std::size_t bytes;
};

FormatInfo format_info(PixelFormat f) {
  switch (f) {
    case PixelFormat::RGBA8:
      return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 4, 4};
    case PixelFormat::R32F:
      return {GL_R32F, GL_RED, GL_FLOAT, 1, 4};
    case PixelFormat::RG32F:
      return {GL_RG32F, GL_RG, GL_FLOAT, 2, 8};
    case PixelFormat::RGBA32F:
      return {GL_RGBA32F, GL_RGBA, GL_FLOAT, 4, 16};
    case PixelFormat::R8UI:
      return {GL_R8UI, GL_RED_INTEGER, GL_UNSIGNED_BYTE, 1, 1};
    case PixelFormat::R32UI:
      return {GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, 1, 4};
  }
  return {GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 4, 4};
}

bool is_integer(PixelFormat f) { return f == PixelFormat::R8UI || f == PixelFormat::R32UI; }

std::string status_name(GLenum s) {
  switch (s) {
    case GL_FRAMEBUFFER_UNDEFINED:
      return "GL_FRAMEBUFFER_UNDEFINED";
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT:
      return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT:
      return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_UNSUPPORTED:
      return "GL_FRAMEBUFFER_UNSUPPORTED";
    case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE:
      return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
    default:
      return "status 0x" + std::to_string(s);
  }
}

Object make_target(GLenum internal, int w, int h) {
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &id);
  Object o(ObjectKind::Texture, id);
  glTextureStorage2D(id, 1, internal, w, h);
  glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  return o;
}

}  // namespace

int channels(PixelFormat f) { return format_info(f).channels; }
std::size_t bytes_per_pixel(PixelFormat f) { return format_info(f).bytes; }

Framebuffer::Framebuffer(int width, int height, std::vector<PixelFormat> colour, bool depth)
    : width_(width), height_(height), formats_(std::move(colour)) {
  GLint max_size = 0, max_draw = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  glGetIntegerv(GL_MAX_DRAW_BUFFERS, &max_draw);
  if (width < 1 || height < 1 || width > max_size || height > max_size)
    throw GlError("framebuffer of " + std::to_string(width) + "x" + std::to_string(height) + " px is outside 1.." +
                  std::to_string(max_size) + " (GL_MAX_RENDERBUFFER_SIZE)");
  if (static_cast<GLint>(formats_.size()) > max_draw)
    throw GlError("framebuffer with " + std::to_string(formats_.size()) + " colour attachments; this GL allows " +
                  std::to_string(max_draw));
  GLuint id = 0;
  glCreateFramebuffers(1, &id);
  fbo_ = Object(ObjectKind::Framebuffer, id);
  std::vector<GLenum> bufs;
  for (std::size_t i = 0; i < formats_.size(); ++i) {
    colour_.push_back(make_target(format_info(formats_[i]).internal, width, height));
    const GLenum att = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(i);
    glNamedFramebufferTexture(id, att, colour_.back().id(), 0);
    bufs.push_back(att);
  }
  if (depth) {
    depth_ = make_target(GL_DEPTH_COMPONENT32F, width, height);
    glNamedFramebufferTexture(id, GL_DEPTH_ATTACHMENT, depth_.id(), 0);
  }
  glNamedFramebufferDrawBuffers(id, static_cast<GLsizei>(bufs.size()), bufs.data());
  const GLenum st = glCheckNamedFramebufferStatus(id, GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE)
    throw GlError("framebuffer " + std::to_string(width) + "x" + std::to_string(height) +
                  " is incomplete: " + status_name(st));
  check("creating a framebuffer");
}

void Framebuffer::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
  glViewport(0, 0, width_, height_);
}

void Framebuffer::clear(int i, const std::array<float, 4>& v) const {
  glClearNamedFramebufferfv(fbo_.id(), GL_COLOR, i, v.data());
}

void Framebuffer::clear(int i, const std::array<std::uint32_t, 4>& v) const {
  const std::array<GLuint, 4> u{v[0], v[1], v[2], v[3]};
  glClearNamedFramebufferuiv(fbo_.id(), GL_COLOR, i, u.data());
}

void Framebuffer::clear_depth(float v) const { glClearNamedFramebufferfv(fbo_.id(), GL_DEPTH, 0, &v); }

PixelBuffer Framebuffer::read(int i, bool flip_rows) const {
  if (i < 0 || i >= static_cast<int>(formats_.size()))
    throw GlError("framebuffer has no colour attachment " + std::to_string(i));
  const PixelFormat f = formats_[static_cast<std::size_t>(i)];
  const FormatInfo fi = format_info(f);
  PixelBuffer out;
  out.width = width_;
  out.height = height_;
  out.format = f;
  const std::size_t row = fi.bytes * static_cast<std::size_t>(width_);
  out.bytes.resize(row * static_cast<std::size_t>(height_));
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_.id());
  glNamedFramebufferReadBuffer(fbo_.id(), GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(i));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // Integer formats have no clamping or conversion to ask for; float ones
  // must come back unclamped.
  if (!is_integer(f)) glClampColor(GL_CLAMP_READ_COLOR, GL_FALSE);
  glReadnPixels(0, 0, width_, height_, fi.format, fi.type, static_cast<GLsizei>(out.bytes.size()), out.bytes.data());
  check("reading back a framebuffer attachment");
  if (flip_rows) {
    std::vector<std::uint8_t> tmp(row);
    for (int y = 0; y < height_ / 2; ++y) {
      std::uint8_t* a = out.bytes.data() + row * static_cast<std::size_t>(y);
      std::uint8_t* b = out.bytes.data() + row * static_cast<std::size_t>(height_ - 1 - y);
      std::memcpy(tmp.data(), a, row);
      std::memcpy(a, b, row);
      std::memcpy(b, tmp.data(), row);
    }
  }
  return out;
}

}  // namespace ibrflow::gl
