// Offscreen render targets: several colour attachments (8-bit, float or
// integer) plus a float depth buffer, and readback into plain byte buffers.
#pragma once

#include "ibrflow/gl/objects.h"

#include <array>
#include <cstdint>
#include <vector>

namespace ibrflow::gl {

enum class PixelFormat { RGBA8, R32F, RG32F, RGBA32F, R8UI, R32UI };
int channels(PixelFormat f);
std::size_t bytes_per_pixel(PixelFormat f);

// Pixels read back from an attachment, tightly packed. Row 0 is window row
// y = 0 (GL's bottom row) unless read with flip_rows, which puts the top row
// first as image files have it.
struct PixelBuffer {
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::RGBA8;
  std::vector<std::uint8_t> bytes;

  int channels() const { return gl::channels(format); }
  template <class T>
  const T* as() const {
    return reinterpret_cast<const T*>(bytes.data());
  }
  // Component c of pixel (x, y); T must match the format (uint8_t, float, uint32_t).
  template <class T>
  T at(int x, int y, int c = 0) const {
    return as<T>()[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
                       static_cast<std::size_t>(channels()) +
                   static_cast<std::size_t>(c)];
  }
};

class Framebuffer {
 public:
  Framebuffer() = default;
  // Attachment i is colour[i] (fragment output location i); `depth` adds a
  // GL_DEPTH_COMPONENT32F buffer. Throws GlError when the size exceeds
  // GL_MAX_RENDERBUFFER_SIZE or the framebuffer is incomplete.
  Framebuffer(int width, int height, std::vector<PixelFormat> colour, bool depth = true);

  int width() const { return width_; }
  int height() const { return height_; }
  GLuint id() const { return fbo_.id(); }
  // Binds it for drawing to all attachments and sets the viewport.
  void bind() const;

  void clear(int attachment, const std::array<float, 4>& value) const;          // normalised/float
  void clear(int attachment, const std::array<std::uint32_t, 4>& value) const;  // integer
  void clear_depth(float value) const;

  // Reads attachment i (waits for rendering to finish).
  PixelBuffer read(int attachment, bool flip_rows = false) const;

 private:
  int width_ = 0, height_ = 0;
  std::vector<PixelFormat> formats_;
  Object fbo_;
  std::vector<Object> colour_;
  Object depth_;
};

}  // namespace ibrflow::gl
