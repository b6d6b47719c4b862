// The viewer's window loop: GLFW events -> FlyCamera -> Renderer -> blit.
#include "ibrflow/viewer/viewer.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/data/stats.h"
#include "ibrflow/gl/gl.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_ibr/sources.h"
#include "ibrflow/artifact.h"
#include "ibrflow/viewer/fly_camera.h"

#include <GLFW/glfw3.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

namespace ibrflow::viewer {
namespace {

using render_ibr::RenderMethod;

constexpr RenderMethod kMethodKeys[] = {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP,
                                        RenderMethod::Selective, RenderMethod::ULR};

struct State {
  std::unique_ptr<render_ibr::Renderer> renderer;
  std::unique_ptr<FlyCamera> camera;
  std::vector<data::Camera> inputs;
  RenderMethod method = RenderMethod::Selective;
  warp::Solver solver = warp::Solver::PerFrame;
  bool labels = false, hole_fill = true;
  bool have_labels = false;  // Selective needs the graph's labels
  int view = 0;
  bool dragging = false;
  double last_x = 0, last_y = 0;
  double speed = 1;  // x camera spacing per second
  std::map<std::string, std::vector<double>> frame_ms;  // "method solver" -> times
};

State* state_of(GLFWwindow* w) { return static_cast<State*>(glfwGetWindowUserPointer(w)); }

void snap_to(State& s, int i) {
  const int n = static_cast<int>(s.inputs.size());
  s.view = ((i % n) + n) % n;
  s.camera->snap(s.inputs[static_cast<std::size_t>(s.view)]);
}

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS) return;
  State& s = *state_of(w);
  if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(w, GLFW_TRUE);
  if (key >= GLFW_KEY_1 && key <= GLFW_KEY_5) {
    const RenderMethod m = kMethodKeys[key - GLFW_KEY_1];
    if (m != RenderMethod::Selective || s.have_labels) s.method = m;
    else std::fprintf(stderr, "ibrflow view: Selective needs labels linked to the render node\n");
  }
  if (key == GLFW_KEY_N || key == GLFW_KEY_PAGE_DOWN) snap_to(s, s.view + 1);
  if (key == GLFW_KEY_P || key == GLFW_KEY_PAGE_UP) snap_to(s, s.view - 1);
  if (key == GLFW_KEY_SPACE) snap_to(s, nearest_camera(s.inputs, s.camera->camera()));
  if (key == GLFW_KEY_O)
    s.solver = s.solver == warp::Solver::PerFrame ? warp::Solver::Prefactored : warp::Solver::PerFrame;
  if (key == GLFW_KEY_L) s.labels = !s.labels;
  if (key == GLFW_KEY_H) s.hole_fill = !s.hole_fill;
}

void on_scroll(GLFWwindow* w, double, double dy) {
  State& s = *state_of(w);
  s.speed = std::clamp(s.speed * std::pow(1.25, dy), 1e-3, 1e3);
}

void on_button(GLFWwindow* w, int button, int action, int) {
  State& s = *state_of(w);
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  s.dragging = action == GLFW_PRESS;
  glfwGetCursorPos(w, &s.last_x, &s.last_y);
}

// Keys held down move and turn the camera by the frame's duration.
void apply_held_keys(GLFWwindow* w, State& s, double dt) {
  auto down = [&](int k) { return glfwGetKey(w, k) == GLFW_PRESS; };
  const double step = s.speed * s.camera->scale() * dt *
                      (down(GLFW_KEY_LEFT_SHIFT) || down(GLFW_KEY_RIGHT_SHIFT) ? 4.0 : 1.0);
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  if (down(GLFW_KEY_W)) m.z() += step;
  if (down(GLFW_KEY_S)) m.z() -= step;
  if (down(GLFW_KEY_D)) m.x() += step;
  if (down(GLFW_KEY_A)) m.x() -= step;
  if (down(GLFW_KEY_E)) m.y() -= step;
  if (down(GLFW_KEY_Q)) m.y() += step;
  s.camera->move(m);
  const double turn = 0.8 * dt;
  double yaw = 0, pitch = 0;
  if (down(GLFW_KEY_RIGHT)) yaw += turn;
  if (down(GLFW_KEY_LEFT)) yaw -= turn;
  if (down(GLFW_KEY_DOWN)) pitch += turn;
  if (down(GLFW_KEY_UP)) pitch -= turn;
  if (s.dragging) {
    double x, y;
    glfwGetCursorPos(w, &x, &y);
    const double f = s.camera->camera().fx > 0 ? s.camera->camera().fx : 1.0;
    yaw += (x - s.last_x) / f;
    pitch += (y - s.last_y) / f;
    s.last_x = x;
    s.last_y = y;
  }
  s.camera->turn(yaw, pitch);
}

// Scripted runs glide from the start view towards the next, so a fixed
// number of frames exercises novel (in-between) cameras, not only inputs.
void scripted_camera(State& s, int frame, int frames) {
  const auto& a = s.inputs[static_cast<std::size_t>(s.view)];
  const auto& b = s.inputs[(static_cast<std::size_t>(s.view) + 1) % s.inputs.size()];
  const double f = frames > 1 ? 0.5 * frame / (frames - 1) : 0.0;
  data::Camera c = a;
  const Eigen::Vector3d centre = (1 - f) * a.centre() + f * b.centre();
  c.t = -c.R * centre;
  s.camera->snap(c);
}

double median(std::vector<double> v) { return data::upper_median(std::move(v)); }

void write_screenshot(GLFWwindow* w, const std::filesystem::path& file) {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(w, &fw, &fh);
  cv::Mat rgba(fh, fw, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fw, fh, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);
  if (!cv::imwrite(file.string(), bgr))
    throw std::runtime_error("cannot write screenshot '" + file.string() + "'");
}

std::string label_of(const State& s) {
  std::string l(render_ibr::to_string(s.method));
  if (render_ibr::uses_solver(s.method)) l += std::string(" ") + std::string(warp::to_string(s.solver));
  return l;
}

void draw_frame(GLFWwindow* w, State& s, const std::string& graph) {
  s.renderer->set_hole_fill(s.hole_fill);
  s.renderer->set_label_overlay(s.labels);
  const render_ibr::FrameStats st = s.renderer->render(s.camera->camera(), s.method, s.solver);
  s.frame_ms[label_of(s)].push_back(st.frame_ms);
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(w, &fw, &fh);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fw, fh);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  // Renderer rows are image rows (top first); the window's row 0 is the bottom.
  glBlitNamedFramebuffer(s.renderer->framebuffer(), 0, 0, 0, s.renderer->width(),
                         s.renderer->height(), 0, fh, fw, 0, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  char title[256];
  std::snprintf(title, sizeof title, "ibrflow view - %s: %s  %.1f ms  (view %d, %ld patches)%s",
                graph.c_str(), label_of(s).c_str(), st.frame_ms, s.view, st.patches,
                s.labels ? "  [labels]" : "");
  glfwSetWindowTitle(w, title);
}

}  // namespace

int run_viewer(const ViewSources& src, const ViewOptions& opt) {
  const auto method = render_ibr::render_method_from_string(opt.method);
  const auto solver = warp::solver_from_string(opt.solver);
  if (!method) {
    std::fprintf(stderr, "ibrflow view: unknown method '%s' (FPLAN, PLAN, SWARP, Selective, ULR)\n",
                 opt.method.c_str());
    return 1;
  }
  if (!solver) {
    std::fprintf(stderr, "ibrflow view: unknown solver '%s' (per_frame, prefactored)\n", opt.solver.c_str());
    return 1;
  }
  if (!glfwInit()) {
    const char* why = nullptr;
    glfwGetError(&why);
    std::fprintf(stderr, "ibrflow view: no display (%s); run under a desktop or xvfb-run\n",
                 why ? why : "glfwInit failed");
    return 1;
  }
  struct Terminate {
    ~Terminate() { glfwTerminate(); }
  } terminate;
  const bool scripted = opt.frames > 0;
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);

  State s;
  s.method = *method;
  s.solver = *solver;
  s.labels = opt.labels;
  try {
    auto port = [&](const char* name) -> const Artifact* {
      const auto it = src.inputs.find(name);
      return it == src.inputs.end() ? nullptr : &it->second;
    };
    for (const char* needed : {"scene", "superpixels", "depth_samples", "planes"})
      if (!port(needed))
        throw std::runtime_error("node '" + src.render_node + "' has no '" + needed + "' input linked");
    render_ibr::SourceArtifacts in{port("scene"), port("superpixels"), port("depth_samples"),
                                   port("planes"), port("labels")};
    s.have_labels = in.labels != nullptr;
    if (s.method == RenderMethod::Selective && !s.have_labels) s.method = RenderMethod::FPLAN;
    std::vector<render_ibr::SourceInput> inputs = render_ibr::read_sources(in);
    if (inputs.empty()) throw std::runtime_error("the scene has no training views to render from");
    for (const auto& i : inputs) s.inputs.push_back(i.view.camera);
    const auto& first = s.inputs.front();
    GLFWwindow* w = glfwCreateWindow(first.width, first.height, "ibrflow view", nullptr, nullptr);
    if (!w) {
      const char* why = nullptr;
      glfwGetError(&why);
      throw std::runtime_error(std::string("cannot open an OpenGL 4.5 core window: ") +
                               (why ? why : "unknown reason"));
    }
    glfwMakeContextCurrent(w);
    glfwSwapInterval(scripted ? 0 : 1);
    glfwSetWindowUserPointer(w, &s);
    glfwSetKeyCallback(w, on_key);
    glfwSetScrollCallback(w, on_scroll);
    glfwSetMouseButtonCallback(w, on_button);
    const std::optional<data::TriMesh> mesh = data::read_scene(*in.scene).mesh;
    // The node's own options (views, ring, z-test, proxy...), so the window
    // shows what the node renders; method and solver stay switchable.
    render_ibr::RenderOptions options;
    if (const auto node_method = render_ibr::method_of_type(src.render_type))
      options = render_ibr::node_params(*node_method, src.render_params).options;
    s.hole_fill = options.hole_fill;
    s.renderer = std::make_unique<render_ibr::Renderer>(std::move(inputs), options,
                                                        mesh ? &*mesh : nullptr);
    s.camera = std::make_unique<FlyCamera>(first, camera_spacing(s.inputs));
    snap_to(s, opt.start_view);
    auto last = std::chrono::steady_clock::now();
    for (int frame = 0; !glfwWindowShouldClose(w) && (!scripted || frame < opt.frames); ++frame) {
      glfwPollEvents();
      const auto now = std::chrono::steady_clock::now();
      const double dt = std::min(0.1, std::chrono::duration<double>(now - last).count());
      last = now;
      if (scripted) scripted_camera(s, frame, opt.frames);
      else apply_held_keys(w, s, dt);
      draw_frame(w, s, src.graph_id);
      if (!opt.screenshot.empty() && scripted && frame == opt.frames - 1) write_screenshot(w, opt.screenshot);
      glfwSwapBuffers(w);
    }
    s.renderer.reset();  // GL objects go before their context
    glfwDestroyWindow(w);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrflow view: %s\n", e.what());
    return 1;
  }
  std::printf("options of node '%s': %s\n", src.render_node.c_str(), src.render_params.dump().c_str());
  for (const auto& [k, v] : s.frame_ms)
    std::printf("%s: %zu frames, median %.2f ms\n", k.c_str(), v.size(), median(v));
  return 0;
}

}  // namespace ibrflow::viewer
