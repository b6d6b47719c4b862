#include "thumbnails.h"

#include "ibrflow/editor/preview_data.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <chrono>

namespace ibrflow::editor {
namespace {

// Big enough for a node at 2.5x zoom; small enough that fifty of them are a
// few MB and their upload does not stall a frame.
constexpr int kMaxSide = 192;

}  // namespace

bool thumbnail_type(DataType t) {
  switch (t) {
    case DataType::Scene:
    case DataType::ImageSet:
    case DataType::DepthMaps:
    case DataType::Superpixels:
    case DataType::Labels:
    case DataType::Renders:
      return true;
    default:
      return false;
  }
}

Thumbnails::~Thumbnails() {
  for (auto& [dir, f] : loading_) f.wait();
  for (auto& [dir, t] : ready_)
    if (t.id) glDeleteTextures(1, &t.id);
}

const Thumbnails::Texture* Thumbnails::get(const std::filesystem::path& dir) {
  if (auto it = ready_.find(dir); it != ready_.end()) return &it->second;
  if (!loading_.count(dir))
    loading_[dir] = std::async(std::launch::async, [dir] {
      Pixels out;
      const PreviewData p = load_preview(dir, 1);
      if (p.images.empty() || p.images[0].width <= 0 || p.images[0].height <= 0) return out;
      const PreviewImage& im = p.images[0];
      // Box filter: each thumbnail pixel averages the source pixels it covers.
      const int step = std::max(1, (std::max(im.width, im.height) + kMaxSide - 1) / kMaxSide);
      out.width = std::max(1, im.width / step);
      out.height = std::max(1, im.height / step);
      out.rgba.resize(static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height) * 4);
      for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
          for (int c = 0; c < 4; ++c) {
            int sum = 0;
            for (int dy = 0; dy < step; ++dy)
              for (int dx = 0; dx < step; ++dx)
                sum += im.rgba[(static_cast<std::size_t>(y * step + dy) * static_cast<std::size_t>(im.width) +
                                static_cast<std::size_t>(x * step + dx)) *
                                   4 +
                               static_cast<std::size_t>(c)];
            out.rgba[(static_cast<std::size_t>(y) * static_cast<std::size_t>(out.width) + static_cast<std::size_t>(x)) *
                         4 +
                     static_cast<std::size_t>(c)] = static_cast<char>(sum / (step * step));
          }
      return out;
    });
  return nullptr;
}

void Thumbnails::poll() {
  for (auto it = loading_.begin(); it != loading_.end();) {
    if (it->second.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ++it;
      continue;
    }
    Texture t;
    try {
      const Pixels px = it->second.get();
      if (px.width > 0) {
        glGenTextures(1, &t.id);
        glBindTexture(GL_TEXTURE_2D, t.id);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, px.width, px.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, px.rgba.data());
        t.width = px.width;
        t.height = px.height;
      }
    } catch (const std::exception&) {
      // An unreadable output gets no thumbnail; the preview panel names the error.
    }
    ready_[it->first] = t;
    it = loading_.erase(it);
    ++generation_;
  }
}

}  // namespace ibrflow::editor
