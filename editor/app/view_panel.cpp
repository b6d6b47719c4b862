#include "view_panel.h"

#include "ibrflow/artifact.h"
#include "ibrflow/view/camera_path.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
#include <imgui.h>
#include <stb_image_write.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace ibrflow::editor {
namespace {

// The keys that act once per press (the held ones are the controller's).
constexpr int kPressKeys[] = {'N',
                              'P',
                              view::key::PageDown,
                              view::key::PageUp,
                              view::key::Space,
                              'K',
                              view::key::Backspace,
                              '1',
                              '2',
                              '3',
                              '4',
                              '5',
                              '6',
                              '7',
                              '8',
                              '9'};

}  // namespace

ViewPanel::~ViewPanel() { close(); }

void ViewPanel::open(const ViewFactory& factory, ViewRequest request,
                     const std::map<std::string, std::filesystem::path>& inputs, const std::string& mode,
                     std::filesystem::path path_file) {
  if (!factory) throw std::runtime_error("node '" + request.node + "' (" + request.type + ") has no interactive view");
  path_file_ = std::move(path_file);
  const bool same = open_ && error_.empty() && request.node == request_.node && request.type == request_.type &&
                    request.params == request_.params && inputs == input_dirs_;
  if (same) {
    mode_ = mode;
    if (view_ && !mode.empty()) view_->set_mode(mode);  // throws naming the mode
    dirty_ = true;
    return;
  }
  close();
  open_ = true;
  request_ = std::move(request);
  input_dirs_ = inputs;
  mode_ = mode;
  loading_ = std::async(std::launch::async, [factory, req = request_, inputs]() mutable {
    for (const auto& [port, dir] : inputs) req.inputs.emplace(port, Artifact::open(dir));
    return factory(req);
  });
}

void ViewPanel::close() {
  if (loading_.valid()) loading_.wait();
  loading_ = {};
  view_.reset();  // GL objects go while the context is current (the App's caller)
  camera_.reset();
  open_ = false;
  error_.clear();
  message_.clear();
  frames_ = 0;
  dirty_ = true;
  active_ = false;
  last_ = {};
  rects_.clear();
}

void ViewPanel::save_path() {
  if (!camera_ || camera_->path().keys.empty()) throw std::runtime_error("no keyframe recorded (K adds one)");
  if (path_file_.empty()) throw std::runtime_error("save the graph first: the camera path goes next to it");
  view::write_camera_path(path_file_, camera_->path());
  message_ = "saved " + std::to_string(camera_->path().keys.size()) + " keyframe(s) to " + path_file_.string();
}

void ViewPanel::save_frame(const std::filesystem::path& png) const {
  if (!view_ || frames_ == 0 || last_.texture == 0) throw std::runtime_error("the view has drawn no frame yet");
  const auto w = static_cast<std::size_t>(last_.width), h = static_cast<std::size_t>(last_.height);
  std::vector<unsigned char> rgb(w * h * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(last_.texture, 0, GL_RGB, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rgb.size()), rgb.data());
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  if (!stbi_write_png(png.string().c_str(), last_.width, last_.height, 3, rgb.data(), last_.width * 3))
    throw std::runtime_error("cannot write '" + png.string() + "'");
}

void ViewPanel::controls() {
  for (const ViewMode& m : view_->modes()) {
    if (!m.available) ImGui::BeginDisabled();
    if (ImGui::RadioButton(m.name.c_str(), view_->mode() == m.name)) {
      view_->set_mode(m.name);
      dirty_ = true;
    }
    if (!m.available) ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
      ImGui::SetTooltip("%s", m.available ? m.doc.c_str() : m.why_not.c_str());
    ImGui::SameLine();
  }
  ImGui::NewLine();
  for (const ViewSwitch& s : view_->switches()) {
    bool on = s.on;
    const std::string label = s.key ? s.name + " (" + s.key + ")" : s.name;
    if (ImGui::Checkbox(label.c_str(), &on)) {
      view_->set_switch(s.name, on);
      dirty_ = true;
    }
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", s.doc.c_str());
    ImGui::SameLine();
  }
  ImGui::NewLine();
  if (ImGui::SmallButton("< prev")) camera_->snap(camera_->anchor() - 1), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("nearest")) camera_->snap_nearest(), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("next >")) camera_->snap(camera_->anchor() + 1), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("key (K)")) camera_->add_keyframe();
  ImGui::SameLine();
  if (camera_->path().keys.empty()) ImGui::BeginDisabled();
  if (ImGui::SmallButton("save path")) {
    try {
      save_path();
    } catch (const std::exception& e) {
      message_ = e.what();
    }
  }
  if (camera_->path().keys.empty()) ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::Text("%zu key(s)", camera_->path().keys.size());
  ImGui::Text("%s  view %d/%zu", last_.status.c_str(), camera_->anchor(), camera_->anchors().size());
  if (!message_.empty()) ImGui::TextDisabled("%s", message_.c_str());
  ImGui::TextDisabled("hover: WASD/QE fly, arrows or drag look, Shift faster, wheel speed, N/P/Space views");
}

// While the panel is hovered: held keys fly by the frame's time, pressed
// keys go to the shared bindings.
void ViewPanel::keys(float dt) {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  if (camera_->fly([](int k) { return ImGui::IsKeyDown(k); }, dt)) active_ = dirty_ = true;
  if (io.MouseWheel != 0) camera_->wheel(io.MouseWheel);
  std::vector<int> press(std::begin(kPressKeys), std::end(kPressKeys));
  for (const ViewSwitch& s : view_->switches())
    if (s.key) press.push_back(static_cast<unsigned char>(s.key));
  for (int k : press)
    if (ImGui::IsKeyPressed(k, false)) {
      bool changed = false;
      const std::string m = view::press_key(k, *camera_, *view_, changed);
      if (!m.empty()) message_ = m;
      dirty_ |= changed;
    }
}

void ViewPanel::image() {
  const float iw = static_cast<float>(std::max(1, last_.width)), ih = static_cast<float>(std::max(1, last_.height));
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float scale = std::max(0.05f, std::min(avail.x / iw, avail.y / ih));
  const ImVec2 size(iw * scale, ih * scale);
  const ImVec2 p = ImGui::GetCursorScreenPos();
  // Alpha is coverage: uncovered pixels show the black behind them.
  ImGui::GetWindowDrawList()->AddRectFilled(p, ImVec2(p.x + size.x, p.y + size.y), IM_COL32(0, 0, 0, 255));
  // Texture row 0 is the image's top row, as ImGui's v = 0 is the top.
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(last_.texture)), size);
  rects_["view_image"] = {p.x, p.y, p.x + size.x, p.y + size.y};
  if (ImGui::IsItemHovered() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
    const ImVec2 d = ImGui::GetIO().MouseDelta;
    camera_->fly([](int) { return false; }, 0, d.x, d.y, scale);
    active_ = dirty_ = true;
  }
}

void ViewPanel::draw(float x, float y) {
  if (!open_) return;
  ImGui::SetNextWindowPos(ImVec2(x, y), ImGuiCond_Appearing);
  ImGui::SetNextWindowSize(ImVec2(560, 540), ImGuiCond_Appearing);
  bool keep = true;
  const std::string title = "View: " + request_.node + "###node_view";
  if (!ImGui::Begin(title.c_str(), &keep, ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoScrollbar)) {
    ImGui::End();
    if (!keep) close();
    return;
  }
  const ImVec2 wp = ImGui::GetWindowPos(), ws = ImGui::GetWindowSize();
  rects_["view"] = {wp.x, wp.y, wp.x + ws.x, wp.y + ws.y};
  try {
    if (loading_.valid() && loading_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      view_ = loading_.get();
      if (!mode_.empty()) view_->set_mode(mode_);
      camera_ = std::make_unique<view::CameraController>(view_->anchors());
      dirty_ = true;
    }
  } catch (const std::exception& e) {
    loading_ = {};
    view_.reset();
    error_ = e.what();
  }
  if (!error_.empty()) {
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(ImVec4(1, 0.5f, 0.45f, 1), "%s", error_.c_str());
    ImGui::PopTextWrapPos();
  } else if (!view_) {
    ImGui::TextDisabled("reading the node's inputs...");
  } else {
    active_ = false;
    try {
      if (dirty_) {
        last_ = view_->render(camera_->camera());
        ++frames_;
        dirty_ = false;
      }
      controls();
      if (ImGui::IsWindowHovered(ImGuiHoveredFlags_ChildWindows)) keys(std::min(0.1f, ImGui::GetIO().DeltaTime));
      image();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  ImGui::End();
  if (!keep) close();
}

}  // namespace ibrflow::editor
