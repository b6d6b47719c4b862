#include "ibrflow/render_ibr/view.h"

#include "ibrflow/data/view_camera.h"
#include "ibrflow/gl/gl.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_ibr/sources.h"

#include <cstdio>
#include <optional>
#include <stdexcept>

namespace ibrflow::render_ibr {
namespace {

constexpr RenderMethod kModes[] = {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP,
                                   RenderMethod::Selective, RenderMethod::ULR};

class RenderView final : public NodeView {
 public:
  RenderView(const ViewRequest& r, RenderMethod method, const ParamTable<NodeParams>& table) {
    try {
      params_ = table.read(r.params);
      check_options(params_.options);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("node '" + r.node + "': " + e.what());
    }
    method_ = method;
    hole_fill_ = params_.options.hole_fill;
    auto port = [&](const char* name) -> const Artifact* {
      const auto it = r.inputs.find(name);
      return it == r.inputs.end() ? nullptr : &it->second;
    };
    for (const char* needed : {"scene", "superpixels", "depth_samples", "planes"})
      if (!port(needed))
        throw std::runtime_error("node '" + r.node + "' has no '" + needed + "' input linked: nothing to view");
    const SourceArtifacts in{port("scene"), port("superpixels"), port("depth_samples"), port("planes"), port("labels")};
    have_labels_ = in.labels != nullptr;
    if (method_ == RenderMethod::Selective && !have_labels_)
      throw std::runtime_error("node '" + r.node + "': Selective needs its 'labels' input linked");
    try {
      sources_ = read_sources(in);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("node '" + r.node + "': " + e.what());
    }
    if (sources_.empty()) throw std::runtime_error("the scene of node '" + r.node + "' has no training views");
    for (const auto& s : sources_) anchors_.push_back(data::to_view_camera(s.view.camera));
    mesh_ = data::read_scene(*in.scene).mesh;
  }

  std::vector<ViewMode> modes() const override {
    std::vector<ViewMode> out;
    for (RenderMethod m : kModes) {
      ViewMode v;
      v.name = std::string(to_string(m));
      v.available = m != RenderMethod::Selective || have_labels_;
      if (!v.available) v.why_not = "Selective needs labels linked to the render node";
      out.push_back(std::move(v));
    }
    return out;
  }
  std::string mode() const override { return std::string(to_string(method_)); }
  void set_mode(const std::string& name) override {
    const auto m = render_method_from_string(name);
    if (!m) throw std::invalid_argument("unknown mode '" + name + "' (FPLAN, PLAN, SWARP, Selective, ULR)");
    if (*m == RenderMethod::Selective && !have_labels_)
      throw std::invalid_argument("mode Selective needs labels linked to the render node");
    method_ = *m;
  }

  std::vector<ViewSwitch> switches() const override {
    return {{"prefactored", "SWARP solver: a prefactored LDLT per view (fast frames) instead of a solve per frame",
             params_.solver == warp::Solver::Prefactored, 'O'},
            {"holes", "fill holes (GPU membrane solve)", hole_fill_, 'H'},
            {"labels", "tint superpixels by their warp method (dark red FPLAN, red PLAN, blue SWARP)", overlay_, 'L'}};
  }
  void set_switch(const std::string& name, bool on) override {
    if (name == "prefactored")
      params_.solver = on ? warp::Solver::Prefactored : warp::Solver::PerFrame;
    else if (name == "holes")
      hole_fill_ = on;
    else if (name == "labels")
      overlay_ = on;
    else
      throw std::invalid_argument("unknown switch '" + name + "' (prefactored, holes, labels)");
  }

  std::vector<ViewCamera> anchors() const override { return anchors_; }

  ViewFrame render(const ViewCamera& camera) override {
    if (!renderer_) build();
    renderer_->set_hole_fill(hole_fill_);
    renderer_->set_label_overlay(overlay_);
    const FrameStats st = renderer_->render(data::from_view_camera(camera), method_, params_.solver);
    ViewFrame f;
    f.framebuffer = renderer_->framebuffer();
    f.texture = renderer_->texture();
    f.width = renderer_->width();
    f.height = renderer_->height();
    f.ms = st.frame_ms;
    char line[160];
    std::snprintf(
        line, sizeof line, "%s%s  %.1f ms (CPU %.1f, GPU %.1f)  %ld patches", mode().c_str(),
        uses_solver(method_) ? (params_.solver == warp::Solver::Prefactored ? " prefactored" : " per_frame") : "",
        st.frame_ms, st.cpu_ms, st.gpu_ms, st.patches);
    f.status = line;
    return f;
  }

 private:
  void build() {
    require_gl45();
    renderer_ = std::make_unique<Renderer>(std::move(sources_), params_.options, mesh_ ? &*mesh_ : nullptr);
    sources_.clear();
  }

  NodeParams params_;
  RenderMethod method_ = RenderMethod::FPLAN;
  bool have_labels_ = false, hole_fill_ = true, overlay_ = false;
  std::vector<SourceInput> sources_;  // until the renderer takes them
  std::optional<data::TriMesh> mesh_;
  std::vector<ViewCamera> anchors_;
  std::unique_ptr<Renderer> renderer_;
};

}  // namespace

void require_gl45() {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 45)
    throw std::runtime_error("the IBR renderers need OpenGL 4.5 core; this context is " + std::to_string(major) + "." +
                             std::to_string(minor));
}

std::unique_ptr<NodeView> make_render_view(const ViewRequest& request, RenderMethod method,
                                           const ParamTable<NodeParams>& params) {
  return std::make_unique<RenderView>(request, method, params);
}

}  // namespace ibrflow::render_ibr
