#include "window.h"

#include "ibrflow/gl/gl.h"
#include "ibrflow/view/controller.h"

#include <GLFW/glfw3.h>
#include <stb_image_write.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace ibrflow::view {
namespace {

struct State {
  NodeView* view = nullptr;
  CameraController* camera = nullptr;
  bool changed = true;
  bool dragging = false;
  double last_x = 0, last_y = 0, drag_x = 0, drag_y = 0;
  std::string message;
};

State& state_of(GLFWwindow* w) { return *static_cast<State*>(glfwGetWindowUserPointer(w)); }

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS) return;
  State& s = state_of(w);
  if (key == GLFW_KEY_ESCAPE) {
    glfwSetWindowShouldClose(w, GLFW_TRUE);
    return;
  }
  try {
    bool changed = false;
    const std::string m = press_key(key, *s.camera, *s.view, changed);
    s.changed |= changed;
    if (!m.empty()) {
      s.message = m;
      std::fprintf(stderr, "ibrflow view: %s\n", m.c_str());
    }
  } catch (const std::invalid_argument& e) {
    s.message = e.what();
  }
}

void on_scroll(GLFWwindow* w, double, double dy) { state_of(w).camera->wheel(dy); }

void on_button(GLFWwindow* w, int button, int action, int) {
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  State& s = state_of(w);
  s.dragging = action == GLFW_PRESS;
  glfwGetCursorPos(w, &s.last_x, &s.last_y);
}

void on_cursor(GLFWwindow* w, double x, double y) {
  State& s = state_of(w);
  if (!s.dragging) return;
  s.drag_x += x - s.last_x;
  s.drag_y += y - s.last_y;
  s.last_x = x;
  s.last_y = y;
}

void write_screenshot(GLFWwindow* w, const std::filesystem::path& file) {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(w, &fw, &fh);
  std::vector<unsigned char> px(static_cast<std::size_t>(fw) * static_cast<std::size_t>(fh) * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, fw, fh, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  // GL rows go bottom-up, PNG rows top-down.
  stbi_flip_vertically_on_write(1);
  if (!stbi_write_png(file.string().c_str(), fw, fh, 3, px.data(), fw * 3))
    throw std::runtime_error("cannot write screenshot '" + file.string() + "'");
}

void apply_switches(NodeView& view, const std::vector<std::string>& switches) {
  for (const std::string& s : switches) {
    const auto eq = s.find('=');
    const std::string name = s.substr(0, eq);
    const std::string value = eq == std::string::npos ? "on" : s.substr(eq + 1);
    if (value != "on" && value != "off") throw std::invalid_argument("--switch " + s + ": the value is 'on' or 'off'");
    view.set_switch(name, value == "on");
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int run_window(const ViewSources& src, std::unique_ptr<NodeView> owned, const WindowOptions& opt) {
  NodeView& view = *owned;
  try {
    if (!opt.mode.empty()) view.set_mode(opt.mode);
    apply_switches(view, opt.switches);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "ibrflow view: %s\n", e.what());
    return 1;
  }
  CameraController camera(view.anchors());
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
  const ViewCamera& first = camera.anchors().front();
  GLFWwindow* w =
      glfwCreateWindow(std::max(first.width, 64), std::max(first.height, 64), "ibrflow view", nullptr, nullptr);
  if (!w) {
    const char* why = nullptr;
    glfwGetError(&why);
    std::fprintf(stderr, "ibrflow view: cannot open an OpenGL 4.5 core window: %s\n", why ? why : "unknown reason");
    return 1;
  }
  glfwMakeContextCurrent(w);
  glfwSwapInterval(scripted ? 0 : 1);
  State s;
  s.view = &view;
  s.camera = &camera;
  glfwSetWindowUserPointer(w, &s);
  glfwSetKeyCallback(w, on_key);
  glfwSetScrollCallback(w, on_scroll);
  glfwSetMouseButtonCallback(w, on_button);
  glfwSetCursorPosCallback(w, on_cursor);
  camera.snap(opt.start_view);
  std::map<std::string, std::vector<double>> frame_ms;  // mode -> times
  int status = 0;
  try {
    auto last = std::chrono::steady_clock::now();
    for (int frame = 0; !glfwWindowShouldClose(w) && (!scripted || frame < opt.frames); ++frame) {
      glfwPollEvents();
      const auto now = std::chrono::steady_clock::now();
      const double dt = std::min(0.1, std::chrono::duration<double>(now - last).count());
      last = now;
      if (scripted) {
        camera.glide(frame, opt.frames);
        s.changed = true;
      } else {
        int fw = 0;
        glfwGetFramebufferSize(w, &fw, nullptr);
        const double zoom = first.width > 0 ? static_cast<double>(fw) / first.width : 1.0;
        s.changed |= camera.fly([&](int k) { return glfwGetKey(w, k) == GLFW_PRESS; }, dt, s.drag_x, s.drag_y, zoom);
        s.drag_x = s.drag_y = 0;
      }
      if (!s.changed) {
        glfwWaitEventsTimeout(0.05);
        continue;
      }
      s.changed = false;
      const ViewFrame f = view.render(camera.camera());
      frame_ms[view.mode()].push_back(f.ms);
      int fw = 0, fh = 0;
      glfwGetFramebufferSize(w, &fw, &fh);
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glViewport(0, 0, fw, fh);
      glClearColor(0, 0, 0, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      // View rows are image rows (top first); the window's row 0 is the bottom.
      glBlitNamedFramebuffer(f.framebuffer, 0, 0, 0, f.width, f.height, 0, fh, fw, 0, GL_COLOR_BUFFER_BIT, GL_LINEAR);
      const std::string title =
          "ibrflow view - " + src.graph_id + ": " + f.status + (s.message.empty() ? "" : "  | " + s.message);
      glfwSetWindowTitle(w, title.c_str());
      if (!opt.screenshot.empty() && scripted && frame == opt.frames - 1) write_screenshot(w, opt.screenshot);
      glfwSwapBuffers(w);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrflow view: %s\n", e.what());
    status = 1;
  }
  if (!camera.path().keys.empty() && !opt.record_path.empty()) {
    try {
      write_camera_path(opt.record_path, camera.path());
      std::printf("camera path: %zu keyframe(s) saved to %s\n", camera.path().keys.size(),
                  opt.record_path.string().c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ibrflow view: %s\n", e.what());
      status = 1;
    }
  }
  owned.reset();  // GL objects go before their context
  glfwDestroyWindow(w);
  if (status == 0) {
    std::printf("params of node '%s': %s\n", src.request.node.c_str(), src.request.params.dump().c_str());
    for (const auto& [k, v] : frame_ms) std::printf("%s: %zu frames, median %.2f ms\n", k.c_str(), v.size(), median(v));
  }
  return status;
}

}  // namespace ibrflow::view
