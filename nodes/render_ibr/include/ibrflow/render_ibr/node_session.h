// What the render nodes share: their params, sources, a Renderer living on
// the node's render thread, timed frames and the renders.json summary, so
// ibr.render.path (nodes/render_path) renders exactly as ibr.render.*.
#pragma once

#include "ibrflow/data/renders.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/node.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_ibr/renderer.h"

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ibrflow::render_ibr::detail {

// A node's params read by its table and checked (as node_params), bad values
// as NodeErrors.
NodeParams params_of(const NodeContext& ctx, const ParamTable<NodeParams>& table);

// The training views with their segmentation, geometry and labels (inputs
// scene, superpixels, depth_samples, planes; labels for Selective).
std::vector<SourceInput> read_node_sources(NodeContext& ctx, RenderMethod method);

double percentile(std::vector<double> v, double q);
double mean(const std::vector<double>& v);

// A Renderer made, used and destroyed on the shared render thread. GL errors
// and bad geometry become NodeErrors.
class NodeRenderer {
 public:
  NodeRenderer(NodeContext& ctx, RenderMethod method, const NodeParams& params, const data::Scene& scene);
  // Sources the caller read (and changed: ibr.render.mixed drops the cars'
  // superpixels) and its own proxy mesh (nullptr: none).
  NodeRenderer(NodeContext& ctx, RenderMethod method, const NodeParams& params, std::vector<SourceInput> sources,
               const data::TriMesh* mesh);
  ~NodeRenderer();
  NodeRenderer(const NodeRenderer&) = delete;
  NodeRenderer& operator=(const NodeRenderer&) = delete;

  // Runs fn on the render thread with the renderer's context current.
  void run(const std::function<void()>& fn);
  Renderer& renderer() { return *r_; }
  gl::RenderThread& thread() { return rt_; }
  // The SWARP systems built before the first frame (empty for FPLAN, PLAN, ULR).
  const PrepareStats& prepared() const { return prepared_; }
  // Frame times only compare when each renderer is timed alone: renderers
  // share the GL thread (llvmpipe: the CPU cores) and the TBB pool of the
  // patch builds. The nodes are exclusive, so a run starts nothing beside
  // them; this lock covers two runs in one process (the editor).
  static std::mutex& timing_alone();

 private:
  gl::RenderThread& rt_;
  std::unique_ptr<Renderer> r_;
  PrepareStats prepared_;
};

// The GL the node renders on, in its outputs' producer record.
void record_gl(NodeContext& ctx, const gl::RenderThread& rt);

// One camera rendered `warmup` times unmeasured, then `repeats` (>= 1) times
// measured, synced or queued back to back (see data/renders.h); the frame is
// the last render read back.
struct TimedFrame {
  data::RenderedFrame frame;  // image, coverage, source views, frame_ms and stage medians
  // frame_ms: one per render synced, one (the throughput) unsynced; the
  // stages one per render.
  std::vector<double> frame_ms, cpu_ms, gpu_ms, warp_ms, upload_ms, submit_ms;
  FrameStats last;
};
TimedFrame render_timed(NodeRenderer& nr, const data::Camera& camera, RenderMethod method, warp::Solver solver,
                        int warmup, int repeats, bool sync = true);

// Summaries of a node's frames for renders.json.
struct RenderTally {
  std::vector<double> frame_ms, cpu_ms, gpu_ms, warp_ms, upload_ms, submit_ms;
  bool synced = true;
  PrepareStats prepared;
  long patches = 0, skipped = 0;
  std::array<long, warp::kMethods> by_method{};
  void add(const TimedFrame& f);
  data::RenderTiming timing(int warmup) const;
  // renderer, options, patches, skipped, patches_by_method (+ proxy for ULR).
  json extra(NodeRenderer& nr, const RenderOptions& o, RenderMethod m) const;
};

}  // namespace ibrflow::render_ibr::detail
