#include "preview.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <imgui.h>

#include <algorithm>
#include <chrono>

namespace ibrflow::editor {

Preview::~Preview() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void Preview::show(const std::filesystem::path& dir, std::string title) {
  title_ = std::move(title);
  error_.clear();
  data_ = {};
  index_ = 0;
  uploaded_ = -1;
  // Decoding a dozen PNGs or depth maps takes long enough to drop frames.
  loading_ = std::async(std::launch::async, [dir] { return load_preview(dir); });
}

void Preview::clear() {
  if (loading_.valid()) loading_.wait();
  loading_ = {};
  title_.clear();
  data_ = {};
}

void Preview::upload() {
  const PreviewImage& im = data_.images[static_cast<std::size_t>(index_)];
  if (!texture_) glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, im.width, im.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, im.rgba.data());
  uploaded_ = index_;
}

void Preview::draw() {
  ImGui::Text("Preview: %s", title_.c_str());
  ImGui::SameLine(ImGui::GetContentRegionAvail().x - 20);
  if (ImGui::SmallButton("x")) {
    clear();
    return;
  }
  if (loading_.valid()) {
    if (loading_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ImGui::TextDisabled("decoding...");
      return;
    }
    try {
      data_ = loading_.get();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
    loading_ = {};
  }
  if (!error_.empty()) {
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(ImVec4(1, 0.5f, 0.45f, 1), "%s", error_.c_str());
    ImGui::PopTextWrapPos();
    return;
  }
  ImGui::TextDisabled("%s, %zu image(s)", data_.type.c_str(), data_.images.size());
  if (!data_.images.empty()) {
    const int n = static_cast<int>(data_.images.size());
    if (n > 1) ImGui::SliderInt("view", &index_, 0, n - 1);
    index_ = std::clamp(index_, 0, n - 1);
    if (uploaded_ != index_) upload();
    const PreviewImage& im = data_.images[static_cast<std::size_t>(index_)];
    ImGui::TextUnformatted(im.label.c_str());
    const float w = ImGui::GetContentRegionAvail().x;
    const float h = w * static_cast<float>(im.height) / static_cast<float>(std::max(1, im.width));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(texture_)), ImVec2(w, h));
  }
  if (!data_.text.empty()) {
    ImGui::BeginChild("preview_text", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar);
    ImGui::TextUnformatted(data_.text.c_str());
    ImGui::EndChild();
  }
}

}  // namespace ibrflow::editor
