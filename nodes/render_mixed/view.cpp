#include "ibrflow/render_mixed/view.h"

#include "ibrflow/data/view_camera.h"
#include "ibrflow/gl/gl.h"
#include "ibrflow/gl/objects.h"
#include "ibrflow/render_ibr/sources.h"
#include "ibrflow/render_ibr/view.h"
#include "ibrflow/render_mixed/sources.h"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <stdexcept>

namespace ibrflow::render_mixed {
namespace {

using render_ibr::Renderer;
using render_ibr::RenderMethod;

constexpr const char* kModes[] = {"Mixed", "Background", "Cars", "Selective"};

class MixedView final : public NodeView {
 public:
  explicit MixedView(const ViewRequest& r) {
    try {
      params_ = param_table().read(r.params);
      render_ibr::check_options(params_.background.options);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("node '" + r.node + "': " + e.what());
    }
    hole_fill_ = params_.background.options.hole_fill;
    auto port = [&](const char* name) -> const Artifact* {
      const auto it = r.inputs.find(name);
      return it == r.inputs.end() ? nullptr : &it->second;
    };
    for (const char* needed : {"scene", "superpixels", "depth_samples", "planes", "labels"})
      if (!port(needed))
        throw std::runtime_error("node '" + r.node + "' has no '" + needed + "' input linked: nothing to view");
    const render_ibr::SourceArtifacts in{port("scene"), port("superpixels"), port("depth_samples"), port("planes"),
                                         port("labels")};
    try {
      plain_sources_ = render_ibr::read_sources(in);
      if (params_.car == CarPass::Ulr && port("poses"))
        cars_ = read_cars(*port("poses"), port("database"), params_.car_mesh);
    } catch (const std::exception& e) {
      throw std::runtime_error("node '" + r.node + "': " + e.what());
    }
    if (plain_sources_.empty()) throw std::runtime_error("the scene of node '" + r.node + "' has no training views");
    for (const auto& s : plain_sources_) anchors_.push_back(data::to_view_camera(s.view.camera));
    background_sources_ = plain_sources_;
    drop_cars(background_sources_, cars_, params_);
    proxy_ = merged(cars_);
    mode_ = cars_.empty() ? "Background" : "Mixed";
  }

  std::vector<ViewMode> modes() const override {
    std::vector<ViewMode> out;
    for (const char* m : kModes) {
      ViewMode v;
      v.name = m;
      v.available = cars_.empty() ? v.name == "Background" || v.name == "Selective" : true;
      if (!v.available) v.why_not = "no posed car (or car=selective): nothing substituted";
      out.push_back(std::move(v));
    }
    return out;
  }
  std::string mode() const override { return mode_; }
  void set_mode(const std::string& name) override {
    for (const auto& m : modes())
      if (m.name == name) {
        if (!m.available) throw std::invalid_argument("mode " + name + ": " + m.why_not);
        mode_ = name;
        return;
      }
    throw std::invalid_argument("unknown mode '" + name + "' (Mixed, Background, Cars, Selective)");
  }

  std::vector<ViewSwitch> switches() const override {
    return {{"holes", "fill the background's holes (GPU membrane solve)", hole_fill_, 'H'}};
  }
  void set_switch(const std::string& name, bool on) override {
    if (name != "holes") throw std::invalid_argument("unknown switch '" + name + "' (holes)");
    hole_fill_ = on;
  }

  std::vector<ViewCamera> anchors() const override { return anchors_; }

  ViewFrame render(const ViewCamera& camera) override {
    const auto t0 = std::chrono::steady_clock::now();
    const data::Camera cam = data::from_view_camera(camera);
    const render_ibr::NodeParams& np = params_.background;
    ViewFrame f;
    const auto show = [&](Renderer& r) {
      f.framebuffer = r.framebuffer();
      f.texture = r.texture();
      f.width = r.width();
      f.height = r.height();
    };
    if (mode_ == "Selective") {
      Renderer& r = renderer(plain_, plain_sources_, np.options, nullptr);
      r.set_hole_fill(hole_fill_);
      r.render(cam, RenderMethod::Selective, np.solver);
      show(r);
    } else if (mode_ == "Cars") {
      Renderer& r = renderer(car_, plain_sources_, car_options(params_), &proxy_);
      r.render(cam, RenderMethod::ULR, np.solver);
      show(r);
    } else {
      Renderer& bg = renderer(background_, background_sources_, np.options, nullptr);
      bg.set_hole_fill(hole_fill_);
      bg.render(cam, RenderMethod::Selective, np.solver);
      if (mode_ == "Background") {
        show(bg);
      } else {
        Renderer& car = renderer(car_, plain_sources_, car_options(params_), &proxy_);
        car.render(cam, RenderMethod::ULR, np.solver);
        render_ibr::Frame frame = bg.read();
        const render_ibr::Frame cf = car.read();
        composite(frame.image, frame.coverage, cf.image, cf.coverage);
        upload(frame);
        f.framebuffer = fbo_.id();
        f.texture = texture_.id();
        f.width = frame.image.cols;
        f.height = frame.image.rows;
      }
    }
    f.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    char line[160];
    std::snprintf(line, sizeof line, "%s  %.1f ms  %zu cars", mode_.c_str(), f.ms, cars_.size());
    f.status = line;
    return f;
  }

 private:
  // A renderer of one pass, made on the first frame that needs it (its
  // sources are copied: the node's passes share the source images).
  Renderer& renderer(std::unique_ptr<Renderer>& r, const std::vector<render_ibr::SourceInput>& sources,
                     const render_ibr::RenderOptions& o, const data::TriMesh* mesh) {
    if (!r) {
      render_ibr::require_gl45();
      r = std::make_unique<Renderer>(sources, o, mesh);
    }
    return *r;
  }

  // The composite (BGR rows top first) into the view's own texture, alpha
  // = coverage, as the renderers' textures hold their frames.
  void upload(const render_ibr::Frame& frame) {
    cv::Mat bgra;
    cv::cvtColor(frame.image, bgra, cv::COLOR_BGR2BGRA);
    cv::Mat alpha = frame.coverage.empty() ? cv::Mat(frame.image.size(), CV_8U, cv::Scalar(255)) : frame.coverage;
    cv::mixChannels(std::vector<cv::Mat>{alpha}, std::vector<cv::Mat>{bgra}, {0, 3});
    if (!texture_ || width_ != bgra.cols || height_ != bgra.rows) {
      gl::TextureSpec spec;
      spec.width = width_ = bgra.cols;
      spec.height = height_ = bgra.rows;
      spec.internal_format = GL_RGBA8;
      spec.format = GL_BGRA;
      spec.mipmaps = false;
      spec.repeat = false;
      texture_ = gl::make_texture(spec, bgra.data);
      GLuint id = 0;
      glCreateFramebuffers(1, &id);
      fbo_ = gl::Object(gl::ObjectKind::Framebuffer, id);
      glNamedFramebufferTexture(id, GL_COLOR_ATTACHMENT0, texture_.id(), 0);
      return;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(texture_.id(), 0, 0, 0, width_, height_, GL_BGRA, GL_UNSIGNED_BYTE, bgra.data);
  }

  MixedParams params_;
  bool hole_fill_ = true;
  std::string mode_;
  std::vector<render_ibr::SourceInput> plain_sources_, background_sources_;
  std::vector<PosedCar> cars_;
  data::TriMesh proxy_;
  std::vector<ViewCamera> anchors_;
  std::unique_ptr<Renderer> background_, car_, plain_;
  gl::Object texture_, fbo_;
  int width_ = 0, height_ = 0;
};

}  // namespace

std::unique_ptr<NodeView> make_mixed_view(const ViewRequest& request) { return std::make_unique<MixedView>(request); }

}  // namespace ibrflow::render_mixed
