#include "ibr_view.h"

#include "ibrflow/artifact.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_ibr/sources.h"
#include "ibrflow/viewer/fly_camera.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace ibrflow::editor {

using render_ibr::RenderMethod;

namespace {

constexpr RenderMethod kMethods[] = {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP,
                                     RenderMethod::Selective, RenderMethod::ULR};

// The standalone viewer's keys: a key adds sign x step along a camera axis
// (x right, y down, z forward), or turns (0 yaw right, 1 pitch down).
struct KeyAxis {
  int key, axis;
  double sign;
};
constexpr KeyAxis kMoveKeys[] = {{GLFW_KEY_W, 2, 1}, {GLFW_KEY_S, 2, -1}, {GLFW_KEY_D, 0, 1},
                                 {GLFW_KEY_A, 0, -1}, {GLFW_KEY_E, 1, -1}, {GLFW_KEY_Q, 1, 1}};
constexpr KeyAxis kLookKeys[] = {{GLFW_KEY_RIGHT, 0, 1}, {GLFW_KEY_LEFT, 0, -1}, {GLFW_KEY_DOWN, 1, 1},
                                 {GLFW_KEY_UP, 1, -1}};

}  // namespace

struct IbrView::State {
  std::map<std::string, std::filesystem::path> inputs;
  std::vector<render_ibr::SourceInput> sources;  // until the renderer takes them
  std::optional<data::TriMesh> mesh;
  std::vector<data::Camera> cameras;
  std::unique_ptr<render_ibr::Renderer> renderer;
  std::unique_ptr<viewer::FlyCamera> camera;
  RenderMethod method = RenderMethod::FPLAN;
  warp::Solver solver = warp::Solver::PerFrame;
  bool have_labels = false, hole_fill = true, overlay = false;
  render_ibr::RenderOptions options;  // the node's
  int view = 0;
  double speed = 1;  // x camera spacing per second
  render_ibr::FrameStats last;
};

namespace {

// Reads the renderer's sources off the UI thread (images, id maps, planes).
std::shared_ptr<IbrView::State> read_state(std::map<std::string, std::filesystem::path> inputs) {
  auto s = std::make_shared<IbrView::State>();
  s->inputs = inputs;
  std::map<std::string, Artifact> arts;
  for (const auto& [port, dir] : inputs) arts.emplace(port, Artifact::open(dir));
  auto port = [&](const char* name) -> const Artifact* {
    const auto it = arts.find(name);
    return it == arts.end() ? nullptr : &it->second;
  };
  s->sources = render_ibr::read_sources({port("scene"), port("superpixels"), port("depth_samples"),
                                         port("planes"), port("labels")});
  if (s->sources.empty()) throw std::runtime_error("the scene has no training views to render from");
  for (const auto& src : s->sources) s->cameras.push_back(src.view.camera);
  s->mesh = data::read_scene(*port("scene")).mesh;
  s->have_labels = port("labels") != nullptr;
  return s;
}

std::optional<RenderMethod> method_named(const std::string& m, bool have_labels) {
  if (m.empty()) return have_labels ? RenderMethod::Selective : RenderMethod::FPLAN;
  return render_ibr::render_method_from_string(m);
}

void snap(IbrView::State& s, int i) {
  const int n = static_cast<int>(s.cameras.size());
  s.view = ((i % n) + n) % n;
  s.camera->snap(s.cameras[static_cast<std::size_t>(s.view)]);
}

}  // namespace

IbrView::IbrView() = default;

IbrView::~IbrView() { close(); }

bool IbrView::loading() const { return loading_.valid(); }

void IbrView::open(const std::string& node, const std::map<std::string, std::filesystem::path>& inputs,
                   const std::string& method, const render_ibr::NodeParams& params) {
  for (const char* needed : {"scene", "superpixels", "depth_samples", "planes"})
    if (!inputs.count(needed))
      throw std::runtime_error("node '" + node + "' has no '" + needed + "' input linked: nothing to view");
  const bool labels = inputs.count("labels") != 0;
  const auto m = method_named(method, labels);
  if (!m) throw std::runtime_error("unknown render method '" + method + "' (FPLAN, PLAN, SWARP, Selective, ULR)");
  if (*m == RenderMethod::Selective && !labels)
    throw std::runtime_error("Selective needs labels linked to node '" + node + "'");
  // The same results again: keep the renderer (and its prepared systems).
  // Changed params do not rebuild it yet: rebuilding the renderer in the
  // editor's context leaves GL_INVALID_VALUE pending and the panel stalls
  // (seen with `set render.views 3` then `view render` in a script); until
  // that is fixed, params are taken when the panel first opens on a node.
  if (open_ && node == node_ && s_ && s_->inputs == inputs && error_.empty()) {
    s_->method = *m;
    dirty_ = true;
    return;
  }
  close();
  open_ = true;
  node_ = node;
  loading_ = std::async(std::launch::async, [inputs, m, params] {
    auto s = read_state(inputs);
    s->method = *m;
    s->options = params.options;
    s->solver = params.solver;
    s->hole_fill = params.options.hole_fill;
    return s;
  });
}

void IbrView::close() {
  if (loading_.valid()) loading_.wait();
  loading_ = {};
  s_.reset();  // GL objects go while the context is current (the App's caller)
  open_ = false;
  error_.clear();
  frames_ = 0;
  dirty_ = true;
  active_ = false;
  rects_.clear();
}

void IbrView::build_renderer() {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 45)
    throw std::runtime_error("the IBR renderers need OpenGL 4.5 core; the editor's context is " +
                             std::to_string(major) + "." + std::to_string(minor));
  State& s = *s_;
  s.renderer = std::make_unique<render_ibr::Renderer>(std::move(s.sources), s.options,
                                                      s.mesh ? &*s.mesh : nullptr);
  s.sources.clear();
  s.camera = std::make_unique<viewer::FlyCamera>(s.cameras.front(), viewer::camera_spacing(s.cameras));
  snap(s, 0);
  dirty_ = true;
}

void IbrView::controls() {
  State& s = *s_;
  for (RenderMethod m : kMethods) {
    const bool off = m == RenderMethod::Selective && !s.have_labels;
    if (off) ImGui::BeginDisabled();
    if (ImGui::RadioButton(std::string(render_ibr::to_string(m)).c_str(), s.method == m)) {
      s.method = m;
      dirty_ = true;
    }
    if (off) {
      ImGui::EndDisabled();
      if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip("Selective needs labels linked to the render node");
    }
    ImGui::SameLine();
  }
  bool pre = s.solver == warp::Solver::Prefactored;
  if (!render_ibr::uses_solver(s.method)) ImGui::BeginDisabled();
  if (ImGui::Checkbox("prefactored", &pre)) {
    s.solver = pre ? warp::Solver::Prefactored : warp::Solver::PerFrame;
    dirty_ = true;
  }
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("SWARP solver: prefactored LDLT per view (fast frames) or a solve per frame");
  if (!render_ibr::uses_solver(s.method)) ImGui::EndDisabled();
  if (ImGui::SmallButton("< prev")) snap(s, s.view - 1), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("nearest")) snap(s, viewer::nearest_camera(s.cameras, s.camera->camera())), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::SmallButton("next >")) snap(s, s.view + 1), dirty_ = true;
  ImGui::SameLine();
  if (ImGui::Checkbox("holes", &s.hole_fill)) dirty_ = true;
  ImGui::SameLine();
  if (ImGui::Checkbox("labels", &s.overlay)) dirty_ = true;
  ImGui::Text("%.1f ms (CPU %.1f, GPU %.1f)  view %d/%zu  %ld patches", s.last.frame_ms, s.last.cpu_ms,
              s.last.gpu_ms, s.view, s.cameras.size(), s.last.patches);
  ImGui::TextDisabled("hover: WASD/QE fly, arrows or drag look, Shift faster, wheel speed");
}

// Keys held while the panel is hovered move the camera by the frame's time.
void IbrView::fly(float dt) {
  State& s = *s_;
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  const double step = s.speed * s.camera->scale() * dt * (io.KeyShift ? 4.0 : 1.0);
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const KeyAxis& k : kMoveKeys)
    if (ImGui::IsKeyDown(k.key)) m[k.axis] += k.sign * step;
  Eigen::Vector2d look = Eigen::Vector2d::Zero();  // yaw (right), pitch (down)
  for (const KeyAxis& k : kLookKeys)
    if (ImGui::IsKeyDown(k.key)) look[k.axis] += k.sign * 0.8 * dt;
  const double yaw = look[0], pitch = look[1];
  if (io.MouseWheel != 0) s.speed = std::clamp(s.speed * std::pow(1.25, io.MouseWheel), 1e-3, 1e3);
  active_ = !m.isZero() || yaw != 0 || pitch != 0;
  if (!active_) return;
  s.camera->move(m);
  s.camera->turn(yaw, pitch);
  dirty_ = true;
}

void IbrView::image() {
  State& s = *s_;
  const float iw = static_cast<float>(s.renderer->width()), ih = static_cast<float>(s.renderer->height());
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float scale = std::max(0.05f, std::min(avail.x / iw, avail.y / ih));
  const ImVec2 size(iw * scale, ih * scale);
  const ImVec2 p = ImGui::GetCursorScreenPos();
  // Alpha is coverage: uncovered pixels show the black behind them.
  ImGui::GetWindowDrawList()->AddRectFilled(p, ImVec2(p.x + size.x, p.y + size.y), IM_COL32(0, 0, 0, 255));
  // Texture row 0 is the image's top row, as ImGui's v = 0 is the top.
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(s.renderer->texture())), size);
  rects_["ibr_view_image"] = {p.x, p.y, p.x + size.x, p.y + size.y};
  if (ImGui::IsItemHovered() && ImGui::IsMouseDragging(ImGuiMouseButton_Left, 0.0f)) {
    const ImVec2 d = ImGui::GetIO().MouseDelta;
    const double f = s.camera->camera().fx > 0 ? s.camera->camera().fx * scale : 1.0;
    s.camera->turn(d.x / f, d.y / f);
    active_ = true;
    dirty_ = true;
  }
}

void IbrView::draw(float x, float y) {
  if (!open_) return;
  ImGui::SetNextWindowPos(ImVec2(x, y), ImGuiCond_Appearing);
  ImGui::SetNextWindowSize(ImVec2(560, 520), ImGuiCond_Appearing);
  bool keep = true;
  const std::string title = "IBR view: " + node_ + "###ibr_view";
  if (!ImGui::Begin(title.c_str(), &keep, ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoScrollbar)) {
    ImGui::End();
    if (!keep) close();
    return;
  }
  const ImVec2 wp = ImGui::GetWindowPos(), ws = ImGui::GetWindowSize();
  rects_["ibr_view"] = {wp.x, wp.y, wp.x + ws.x, wp.y + ws.y};
  try {
    if (loading_.valid()) {
      if (loading_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        s_ = loading_.get();
        build_renderer();
      }
    }
  } catch (const std::exception& e) {
    loading_ = {};
    s_.reset();
    error_ = e.what();
  }
  if (!error_.empty()) {
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(ImVec4(1, 0.5f, 0.45f, 1), "%s", error_.c_str());
    ImGui::PopTextWrapPos();
  } else if (!s_ || !s_->renderer) {
    ImGui::TextDisabled("reading the source views...");
  } else {
    active_ = false;
    controls();
    if (ImGui::IsWindowHovered(ImGuiHoveredFlags_ChildWindows)) fly(std::min(0.1f, ImGui::GetIO().DeltaTime));
    try {
      if (dirty_) {
        s_->renderer->set_hole_fill(s_->hole_fill);
        s_->renderer->set_label_overlay(s_->overlay);
        s_->last = s_->renderer->render(s_->camera->camera(), s_->method, s_->solver);
        ++frames_;
        dirty_ = false;
      }
      image();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  ImGui::End();
  if (!keep) close();
}

}  // namespace ibrflow::editor
