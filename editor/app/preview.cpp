#include "preview.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace ibrflow::editor {

Preview::~Preview() {
  if (texture_) glDeleteTextures(1, &texture_);
}

void Preview::show(const std::filesystem::path& dir, std::string title) {
  strokes_.reset();
  saved_ = {};
  stroke_error_.clear();
  title_ = std::move(title);
  error_.clear();
  data_ = {};
  index_ = 0;
  uploaded_ = -1;
  // Decoding a dozen PNGs or depth maps takes long enough to drop frames.
  loading_ = std::async(std::launch::async, [dir] { return load_preview(dir); });
}

void Preview::show_strokes(const std::filesystem::path& dir, std::string title, std::unique_ptr<StrokeEditor> strokes,
                           std::function<void()> saved) {
  show(dir, std::move(title));
  strokes_ = std::move(strokes);
  saved_ = std::move(saved);
}

void Preview::clear() {
  if (loading_.valid()) loading_.wait();
  loading_ = {};
  title_.clear();
  data_ = {};
  strokes_.reset();
  saved_ = {};
}

void Preview::changed(bool saved) {
  if (saved && saved_) saved_();
}

void Preview::stroke(const std::string& view, int label, const std::vector<std::array<double, 2>>& points) {
  if (!strokes_) throw std::runtime_error("the preview is not drawing strokes");
  const auto it =
      std::find_if(data_.images.begin(), data_.images.end(), [&](const PreviewImage& im) { return im.label == view; });
  if (it == data_.images.end()) throw std::runtime_error("the preview has no image of view '" + view + "'");
  index_ = static_cast<int>(it - data_.images.begin());
  strokes_->set_label(label);
  strokes_->begin(view);
  for (const auto& p : points) strokes_->extend(p[0], p[1]);
  changed(strokes_->end());
}

bool Preview::undo_stroke(const std::string& view) {
  if (!strokes_ || !strokes_->undo(view)) return false;
  changed(true);
  return true;
}

void Preview::stroke_controls() {
  const std::vector<std::string>& labels = strokes_->labels();
  ImGui::TextUnformatted("draw:");
  for (int i = 0; i < static_cast<int>(labels.size()); ++i) {
    ImGui::SameLine();
    if (ImGui::RadioButton(labels[static_cast<std::size_t>(i)].c_str(), strokes_->label() == i)) strokes_->set_label(i);
  }
  const std::string view = data_.images.empty() ? std::string() : data_.images[static_cast<std::size_t>(index_)].label;
  ImGui::SameLine();
  try {
    if (ImGui::SmallButton("undo stroke")) undo_stroke(view);
    ImGui::SameLine();
    if (ImGui::SmallButton("clear view")) changed(strokes_->clear(view));
  } catch (const std::exception& e) {
    stroke_error_ = e.what();
  }
  ImGui::TextDisabled("%zu stroke(s) in this view, %zu in all: %s", strokes_->strokes().of(view).size(),
                      strokes_->strokes().count(), strokes_->file().string().c_str());
  if (!stroke_error_.empty()) ImGui::TextColored(ImVec4(1, 0.5f, 0.45f, 1), "%s", stroke_error_.c_str());
}

// Drag on the image draws; the stroke is saved when the button is let go.
// An invisible button over the image holds the mouse while it is down.
void Preview::stroke_mouse(const PreviewImage& im) {
  ImGui::SetCursorScreenPos(ImVec2(rect_[0], rect_[1]));
  ImGui::InvisibleButton("strokes", ImVec2(rect_[2] - rect_[0], rect_[3] - rect_[1]));
  if (ImGui::IsItemActivated()) strokes_->begin(im.label);
  if (ImGui::IsItemActive()) {
    const ImVec2 m = ImGui::GetMousePos();
    if (const auto p = image_pixel(rect_, im.width, im.height, m.x, m.y)) strokes_->extend((*p)[0], (*p)[1]);
  }
  if (ImGui::IsItemDeactivated()) {
    try {
      changed(strokes_->end());
    } catch (const std::exception& e) {
      stroke_error_ = e.what();
    }
  }
}

void Preview::stroke_overlay(const PreviewImage& im) const {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  // One colour per label: the first green (floor), the second red (other).
  static const ImU32 colours[] = {IM_COL32(60, 230, 90, 255), IM_COL32(240, 70, 60, 255), IM_COL32(250, 210, 60, 255),
                                  IM_COL32(80, 170, 250, 255)};
  auto line = [&](const std::vector<std::array<double, 2>>& pts, int label) {
    std::vector<ImVec2> screen;
    for (const auto& p : pts) {
      const auto q = screen_point(rect_, im.width, im.height, p[0], p[1]);
      screen.emplace_back(q[0], q[1]);
    }
    const ImU32 c = colours[static_cast<std::size_t>(std::max(0, label)) % 4];
    if (screen.size() == 1)
      dl->AddCircleFilled(screen[0], 3, c);
    else
      dl->AddPolyline(screen.data(), static_cast<int>(screen.size()), c, ImDrawFlags_None, 3);
  };
  const auto& labels = strokes_->labels();
  for (const Stroke& s : strokes_->strokes().of(im.label))
    line(s.points, static_cast<int>(std::find(labels.begin(), labels.end(), s.label) - labels.begin()));
  if (strokes_->drawing() && strokes_->drawing_view() == im.label && !strokes_->points().empty())
    line(strokes_->points(), strokes_->label());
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
    if (strokes_) stroke_controls();
    const float w = ImGui::GetContentRegionAvail().x;
    const float h = w * static_cast<float>(im.height) / static_cast<float>(std::max(1, im.width));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(texture_)), ImVec2(w, h));
    const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
    rect_ = {a.x, a.y, b.x, b.y};
    if (strokes_) {
      stroke_mouse(im);
      stroke_overlay(im);
    }
  }
  if (!data_.text.empty()) {
    ImGui::BeginChild("preview_text", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar);
    ImGui::TextUnformatted(data_.text.c_str());
    ImGui::EndChild();
  }
}

}  // namespace ibrflow::editor
