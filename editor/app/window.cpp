#include "window.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <stb_image_write.h>

#include "ibrflow/data/stats.h"
#include "ibrflow/fsutil.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ibrflow::editor {
namespace {

void on_glfw_error(int code, const char* what) {
  std::fprintf(stderr, "ibrflow-editor: GLFW error %d: %s\n", code, what);
}

GLFWwindow* open_window(int w, int h) {
  // 4.5 core first (as the renderers use); 3.3 core still draws the UI.
  for (auto [major, minor] : {std::pair{4, 5}, std::pair{3, 3}}) {
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, major);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, minor);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    if (GLFWwindow* win = glfwCreateWindow(w, h, "ibrflow-editor", nullptr, nullptr)) return win;
  }
  return nullptr;
}

double median(std::vector<double> v) { return data::upper_median(std::move(v)); }

// ui_ms: building the UI (ImGui + our draw lists); ms: the whole frame to glFinish.
double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// ms: each frame from NewFrame to glFinish (wall); ui_ms: building the UI;
// cpu_ms: CPU time of every thread (llvmpipe's too) per frame, which a busy
// machine inflates less than wall time.
void report(std::vector<double> ms, const std::vector<double>& ui_ms, double cpu_ms, const App& app, int vertices) {
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  const auto q = [&](double f) { return ms[static_cast<std::size_t>(f * static_cast<double>(ms.size() - 1))]; };
  const long redraws = app.canvas_redraws();
  const std::string canvas = redraws < 0 ? std::string("canvas drawn every frame")
                                         : "canvas cached, redrawn " + std::to_string(redraws) + " times";
  std::printf(
      "frame time: median %.3f ms (UI build %.3f ms, rest GL), p90 %.3f ms, max %.3f ms, CPU %.3f ms/frame "
      "over %zu frames; %zu nodes, %d vertices, %s; GL_RENDERER %s\n",
      q(0.5), median(ui_ms), q(0.9), ms.back(), cpu_ms, ms.size(), app.doc().graph().nodes.size(), vertices,
      canvas.c_str(), reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
  std::fflush(stdout);
}

}  // namespace

void write_screenshot(const App& app, const std::filesystem::path& file, int w, int h) {
  std::vector<unsigned char> px(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
  // GL rows go bottom-up, PNG rows top-down; drop alpha (the UI is opaque).
  std::vector<unsigned char> rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 3 +
            static_cast<std::size_t>(c)] =
            px[(static_cast<std::size_t>(h - 1 - y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 4 +
               static_cast<std::size_t>(c)];
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  if (!stbi_write_png(file.string().c_str(), w, h, 3, rgb.data(), w * 3))
    throw std::runtime_error("cannot write screenshot '" + file.string() + "'");
  json nodes = json::object();
  for (const auto& [id, r] : app.title_rects()) nodes[id] = {{"title", {r[0], r[1], r[2], r[3]}}};
  // What the canvas drew beyond the rectangles: title font size, thumbnails, links.
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  for (const auto& [id, r] : app.view().rects) {
    nodes[id]["title_px"] = r.title_px * scale.y;
    if (r.thumb)
      nodes[id]["thumbnail"] = {r.thumb->x * scale.x, r.thumb->y * scale.y, r.thumb->z * scale.x, r.thumb->w * scale.y};
  }
  const CanvasView::LinkStats& ls = app.view().link_stats;
  const json links = {{"curves", ls.curves}, {"stubs", ls.stubs}, {"segments", ls.segments}, {"hidden", ls.hidden}};
  std::filesystem::path layout = file;
  layout += ".layout.json";
  json panels = json::object();
  for (const auto& [id, r] : app.panel_rects()) panels[id] = {r[0], r[1], r[2], r[3]};
  write_file_atomic(layout,
                    json{{"width", w},
                         {"height", h},
                         {"zoom", app.view().zoom},
                         {"nodes", nodes},
                         {"panels", panels},
                         {"links", links}}
                            .dump(2) +
                        "\n",
                    false);
}

int run_window(App& app, const LoopOptions& o) {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    std::fprintf(stderr,
                 "ibrflow-editor: cannot open a window (no display? DISPLAY=%s); "
                 "run it under xvfb-run for headless use\n",
                 std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "");
    return 1;
  }
  GLFWwindow* win = open_window(o.width, o.height);
  if (!win) {
    std::fprintf(stderr, "ibrflow-editor: no OpenGL 3.3+ core context available\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(win);
  glfwSwapInterval(o.interactive ? 1 : 0);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // layout is fixed; never write imgui.ini into the user's folder
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(win, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");

  int code = 0;
  std::vector<double> frame_ms, ui_ms;
  int vertices = 0;
  double cpu0 = 0;
  for (int frame = 1;; ++frame) {
    bool more = true;
    if (o.script) more = o.script->step();
    if (o.interactive && !o.script && !app.animating())
      glfwWaitEventsTimeout(0.5);
    else
      glfwPollEvents();
    const auto t0 = std::chrono::steady_clock::now();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    app.frame();
    ImGui::Render();
    const auto t_ui = std::chrono::steady_clock::now();
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(win, &fw, &fh);
    glViewport(0, 0, fw, fh);
    glClearColor(0.1f, 0.1f, 0.11f, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    vertices = ImGui::GetDrawData()->TotalVtxCount;
    if (o.report_frame_time) {
      glFinish();  // count llvmpipe's rasterisation, not just command submission
      // The first frames build font atlases and shaders: not idle frames.
      if (frame == 5) cpu0 = cpu_seconds();
      if (frame > 5) {
        frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        ui_ms.push_back(std::chrono::duration<double, std::milli>(t_ui - t0).count());
      }
    }
    std::optional<std::filesystem::path> shot = o.script ? o.script->take_screenshot() : std::nullopt;
    const bool last = (o.frames > 0 && frame >= o.frames) || (o.script && !more);
    if (!shot && last && o.screenshot) shot = o.screenshot;
    if (shot) {
      try {
        write_screenshot(app, *shot, fw, fh);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "ibrflow-editor: %s\n", e.what());
        code = 1;
      }
    }
    glfwSwapBuffers(win);
    // Xvfb and some drivers ignore vsync: cap the rate while polling so the
    // UI does not take the cores a run needs (not when measuring frames).
    if (!o.report_frame_time && (!o.interactive || app.animating()))
      std::this_thread::sleep_until(t0 + std::chrono::milliseconds(16));
    if (glfwWindowShouldClose(win)) {
      if (!o.interactive) break;
      glfwSetWindowShouldClose(win, GLFW_FALSE);
      app.request_quit();
    }
    if (app.quit_requested() || last) break;
  }
  if (o.script && o.script->failed()) {
    std::fprintf(stderr, "ibrflow-editor: %s\n", o.script->error().c_str());
    code = 1;
  }
  if (o.report_frame_time)
    report(frame_ms, ui_ms,
           frame_ms.empty() ? 0.0 : 1e3 * (cpu_seconds() - cpu0) / static_cast<double>(frame_ms.size()), app, vertices);
  app.cancel_run();
  app.release_gl();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(win);
  glfwTerminate();
  return code;
}

}  // namespace ibrflow::editor
