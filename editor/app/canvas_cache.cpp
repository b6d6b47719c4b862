#include "canvas_cache.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace ibrflow::editor {

CanvasCache::CanvasCache() = default;

CanvasCache::~CanvasCache() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (texture_) glDeleteTextures(1, &texture_);
}

void CanvasCache::ensure_target(int w, int h) {
  if (texture_ && w == w_ && h == h_) return;
  if (!texture_) glGenTextures(1, &texture_);
  if (!fbo_) glGenFramebuffers(1, &fbo_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  // One texel per framebuffer pixel: nearest keeps the text exactly as drawn.
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  w_ = w;
  h_ = h;
}

ImDrawList* CanvasCache::begin(ImVec2 origin, ImVec2 size, const std::string& key) {
  if (size.x < 1 || size.y < 1) return nullptr;
  if (texture_ && key == key_) return nullptr;
  key_ = key;
  origin_ = origin;
  size_ = size;
  if (!list_) list_ = std::make_unique<ImDrawList>(ImGui::GetDrawListSharedData());
  list_->_ResetForNewFrame();
  list_->PushTextureID(ImGui::GetIO().Fonts->TexID);
  list_->PushClipRect(origin, ImVec2(origin.x + size.x, origin.y + size.y));
  return list_.get();
}

void CanvasCache::end() {
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  ensure_target(std::max(1, static_cast<int>(std::lround(size_.x * scale.x))),
                std::max(1, static_cast<int>(std::lround(size_.y * scale.y))));
  ImDrawList* lists[] = {list_.get()};
  ImDrawData dd;
  dd.Valid = true;
  dd.CmdLists = lists;
  dd.CmdListsCount = 1;
  dd.TotalVtxCount = list_->VtxBuffer.Size;
  dd.TotalIdxCount = list_->IdxBuffer.Size;
  dd.DisplayPos = origin_;
  dd.DisplaySize = size_;
  dd.FramebufferScale = scale;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glDisable(GL_SCISSOR_TEST);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(&dd);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  ++redraws_;
}

void CanvasCache::show(ImDrawList* dl) const {
  if (!texture_) return;
  // The texture's row 0 is the canvas's bottom (GL's framebuffer convention).
  dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(texture_)), origin_,
               ImVec2(origin_.x + size_.x, origin_.y + size_.y), ImVec2(0, 1), ImVec2(1, 0));
}

}  // namespace ibrflow::editor
