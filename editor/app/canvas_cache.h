// The canvas drawn once into a texture and shown as one quad while nothing it
// depends on changes: llvmpipe's cost is per triangle, and an idle canvas of
// 50 nodes is thousands of them (text, curves, pins) for the same pixels.
#pragma once

#include <imgui.h>

#include <memory>
#include <string>

namespace ibrflow::editor {

class CanvasCache {
 public:
  CanvasCache();
  ~CanvasCache();  // frees the texture: the GL context must still be current
  CanvasCache(const CanvasCache&) = delete;
  CanvasCache& operator=(const CanvasCache&) = delete;

  // A draw list to fill with the canvas (screen coordinates, the rectangle
  // origin..origin + size) when `key` differs from the cached one; nullptr
  // when the texture already holds it.
  ImDrawList* begin(ImVec2 origin, ImVec2 size, const std::string& key);
  // Renders what was drawn since begin() into the texture.
  void end();
  // Adds the cached canvas to `dl` (one textured quad).
  void show(ImDrawList* dl) const;
  void invalidate() { key_.clear(); }
  long redraws() const { return redraws_; }

 private:
  void ensure_target(int w, int h);

  std::unique_ptr<ImDrawList> list_;
  std::string key_;
  ImVec2 origin_{0, 0}, size_{0, 0};
  unsigned fbo_ = 0, texture_ = 0;
  int w_ = 0, h_ = 0;
  long redraws_ = 0;
};

}  // namespace ibrflow::editor
