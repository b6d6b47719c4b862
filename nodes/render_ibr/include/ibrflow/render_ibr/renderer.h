// The OpenGL 4.5 core renderers of selective IBR (thesis ch. 3): FPLAN, PLAN,
// SWARP and Selective draw every superpixel of the k nearest source views
// into a layer per view, blend the layers per pixel (soft z-test, ULR angle
// weights) and fill holes with a GPU membrane solve; ULR (Buehler 2001, SIBR
// ulr_v3 per pixel) is the baseline on a mesh or superpixel proxy.
//
// The Renderer only makes GL calls: it works in whatever context is current
// (the node's RenderThread, or a viewer's window). Construct, render and
// destroy it in the same context. The result stays on the GPU as a texture
// (RGBA8, sRGB-encoded colour, alpha = coverage) until read().
#pragma once

#include "ibrflow/data/labels.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/warp/superpixel_warp.h"

#include <opencv2/core.hpp>

#include <array>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

namespace ibrflow::render_ibr {

enum class RenderMethod { FPLAN, PLAN, SWARP, Selective, ULR };
std::string_view to_string(RenderMethod m);  // "FPLAN", "PLAN", "SWARP", "Selective", "ULR"
std::optional<RenderMethod> render_method_from_string(std::string_view s);
// Whether the method warps superpixels with SWARP systems (and so has a solver).
bool uses_solver(RenderMethod m);

// ULR geometry proxy: the scene mesh, or the chosen views' fronto-parallel
// superpixels (the synthesized depth).
enum class Proxy { Mesh, Superpixels };

// One training view as the renderer needs it.
struct SourceInput {
  cv::Mat image;                              // 8-bit BGR, the camera's size
  cv::Mat superpixels;                        // CV_32S ids, the camera's size
  warp::SourceView view;                      // camera and superpixel geometry (make_source_view)
  std::vector<data::SuperpixelLabel> labels;  // by superpixel id; Selective only
};

struct RenderOptions {
  int views = 4;                  // k nearest source views blended per frame
  warp::WarpOptions warp;         // grid, shape weight, synthetic sample weight, expand_px
  double ring_weight = 0.05;      // weight of crack-filling ring fragments (x the core's)
  double ring_depth_push = 0.01;  // ring fragments pushed back by this fraction of depth
  double synthetic_blend = 0.3;   // weight of superpixels whose depth is synthetic only
  double depth_epsilon = 0.05;    // soft z-test: layers within this fraction of the front-most
  // Only layers whose blend weight is at least this fraction of the pixel's
  // largest define the front of the soft z-test, so a crack-filling ring,
  // a synthetic-only superpixel or (Selective) a less probable label never
  // hides a better supported surface behind it; 0: plain front-most.
  double front_trust = 1.0;
  bool hole_fill = true;
  bool use_probability = true;  // Selective: weight x label probability (Eq. 3.18)
  Proxy proxy = Proxy::Mesh;    // ULR; Superpixels when there is no mesh
  // Tint every superpixel with its warp method's colour (thesis Fig. 3.9:
  // dark red FPLAN, red PLAN, blue SWARP): the viewer's label overlay.
  bool label_overlay = false;
};

// Throws std::invalid_argument naming the option and value.
void check_options(const RenderOptions& o);

// Indices of the (at most k) source cameras nearest to `novel` by centre
// distance, nearest first, leaving out those facing away (dot of viewing
// directions <= 0). Ties keep source order.
std::vector<int> choose_views(const std::vector<data::Camera>& sources, const data::Camera& novel, int k);

// Where a frame's time goes. CPU stages are wall times on the calling
// thread; gpu_ms is the GL's own time for the frame's commands
// (GL_TIME_ELAPSED), which overlaps the CPU's unless the frame is synced.
struct FrameStats {
  double frame_ms = 0;     // render() wall time: the CPU stages, plus the wait for the GL when synced
  double cpu_ms = 0;       // warp + upload + submit
  double warp_ms = 0;      // view choice, patches and SWARP solves (TBB over views)
  double upload_ms = 0;    // vertex upload
  double submit_ms = 0;    // issuing the draws, blend, hole filling and resolve
  double gpu_ms = -1;      // GL time of upload + draws; -1 until known (unsynced: take_gpu_ms)
  std::vector<int> views;  // chosen source views
  long patches = 0;        // superpixel patches drawn
  long skipped = 0;        // superpixels its method could not render (or label none)
  std::array<long, warp::kMethods> by_method{};  // patches drawn per warp method
};

// What prepare() cost: the SWARP systems of each view (wall ms of each view's
// build; views build in parallel, so they sum to more than wall_ms).
struct PrepareStats {
  double wall_ms = 0;
  std::vector<double> view_ms;
};

// The last frame read back: BGR 8-bit, coverage 255 where a view gave data
// (before hole filling).
struct Frame {
  cv::Mat image;
  cv::Mat coverage;
};

class Renderer {
 public:
  // Uploads images and id maps and prepares the ULR depth maps. All source
  // images must share one size. `mesh` (optional) is the ULR proxy. Throws
  // std::invalid_argument for inconsistent input, gl::GlError for GL failures.
  Renderer(std::vector<SourceInput> sources, const RenderOptions& options, const data::TriMesh* mesh = nullptr);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Builds the SWARP systems of every view for a solver (done on first use
  // otherwise, inside that frame's time). A second call costs nothing.
  PrepareStats prepare(warp::Solver solver);

  // Renders `novel` (its size is the frame's). No chosen view gives an empty
  // frame with zero coverage. Synced (the default), it waits for the GL
  // (glFinish) and knows its gpu_ms; unsynced, frames queue up back to back
  // as a viewer's do, and take_gpu_ms() gives their GPU times later.
  FrameStats render(const data::Camera& novel, RenderMethod method, warp::Solver solver = warp::Solver::PerFrame);
  void set_sync(bool wait_for_gl);
  // Waits for the GL, then the GPU times of the unsynced frames since the
  // last call, in render order.
  std::vector<double> take_gpu_ms();

  // The last frame: RGBA8 texture and its framebuffer (window row = image
  // row, so a viewer flips it on display); 0 before the first render.
  unsigned texture() const;
  unsigned framebuffer() const;
  int width() const;
  int height() const;
  Frame read() const;
  // Blended linear colour before encoding, RGBA float (alpha = coverage),
  // rows top first: for checks of finiteness and hole filling.
  cv::Mat read_linear() const;

  const RenderOptions& options() const;
  // Switches that do not invalidate prepared SWARP systems, for viewers.
  void set_hole_fill(bool on);
  void set_label_overlay(bool on);
  int source_count() const;
  const data::Camera& source_camera(int i) const;
  bool has_mesh() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ibrflow::render_ibr
