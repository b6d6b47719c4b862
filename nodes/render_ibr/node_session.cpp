#include "ibrflow/render_ibr/node_session.h"

#include "ibrflow/render_ibr/sources.h"

#include <algorithm>
#include <chrono>
#include <numeric>

namespace ibrflow::render_ibr::detail {
namespace {

json options_json(const RenderOptions& o, RenderMethod m) {
  json j = {{"views", o.views},
            {"expand_px", o.warp.expand_px},
            {"ring_weight", o.ring_weight},
            {"synthetic_blend", o.synthetic_blend},
            {"depth_epsilon", o.depth_epsilon},
            {"front_trust", o.front_trust},
            {"hole_fill", o.hole_fill}};
  if (uses_solver(m)) {
    j["grid"] = o.warp.grid;
    j["shape_weight"] = o.warp.shape_weight;
    j["synthetic_weight"] = o.warp.synthetic_weight;
  }
  if (m == RenderMethod::Selective) j["use_probability"] = o.use_probability;
  return j;
}

}  // namespace

NodeParams params_of(const NodeContext& ctx, const ParamTable<NodeParams>& table) {
  try {
    NodeParams p = table.read(ctx.params());
    check_options(p.options);
    return p;
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

std::vector<SourceInput> read_node_sources(NodeContext& ctx, RenderMethod method) {
  SourceArtifacts in;
  in.scene = &ctx.input("scene");
  in.superpixels = &ctx.input("superpixels");
  in.depth_samples = &ctx.input("depth_samples");
  in.planes = &ctx.input("planes");
  if (method == RenderMethod::Selective) {
    if (!ctx.has_input("labels"))
      throw NodeError("input 'labels' is required by " + type_id(method) + ": link the labelling node's labels output");
    in.labels = &ctx.input("labels");
  }
  try {
    return read_sources(in, [&] { ctx.check_cancel(); });
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

double mean(const std::vector<double>& v) {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

NodeRenderer::NodeRenderer(NodeContext& ctx, RenderMethod method, const NodeParams& params, const data::Scene& scene)
    : NodeRenderer(ctx, method, params, read_node_sources(ctx, method), scene.mesh ? &*scene.mesh : nullptr) {}

NodeRenderer::NodeRenderer(NodeContext& ctx, RenderMethod method, const NodeParams& params,
                           std::vector<SourceInput> sources, const data::TriMesh* mesh)
    : rt_(gl::RenderThread::shared()) {
  ctx.progress(0.05, "read " + std::to_string(sources.size()) + " source views");
  try {
    run([&] {
      r_ = std::make_unique<Renderer>(std::move(sources), params.options, mesh);
      if (uses_solver(method)) prepared_ = r_->prepare(params.solver);
    });
  } catch (...) {
    if (r_) rt_.run([&] { r_.reset(); });  // the renderer dies on the render thread whatever happens
    throw;
  }
}

NodeRenderer::~NodeRenderer() {
  if (r_) rt_.run([&] { r_.reset(); });
}

void NodeRenderer::run(const std::function<void()>& fn) {
  try {
    rt_.run(fn);
  } catch (const gl::GlError& e) {
    throw NodeError(std::string("OpenGL: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

std::mutex& NodeRenderer::timing_alone() {
  static std::mutex m;
  return m;
}

void record_gl(NodeContext& ctx, const gl::RenderThread& rt) {
  const gl::ContextInfo& i = rt.info();
  ctx.record("gl_renderer", i.gl_renderer);
  ctx.record("gl_vendor", i.gl_vendor);
  ctx.record("gl_version", i.gl_version);
}

TimedFrame render_timed(NodeRenderer& nr, const data::Camera& camera, RenderMethod method, warp::Solver solver,
                        int warmup, int repeats, bool sync) {
  using Clock = std::chrono::steady_clock;
  TimedFrame out;
  data::RenderedFrame& f = out.frame;
  nr.run([&] {
    Renderer& r = nr.renderer();
    r.set_sync(true);
    for (int w = 0; w < warmup; ++w) r.render(camera, method, solver);
    r.set_sync(sync);
    const int n = std::max(1, repeats);
    const auto t0 = Clock::now();
    for (int t = 0; t < n; ++t) {
      out.last = r.render(camera, method, solver);
      if (sync) {
        out.frame_ms.push_back(out.last.frame_ms);
        out.gpu_ms.push_back(out.last.gpu_ms);
      }
      out.cpu_ms.push_back(out.last.cpu_ms);
      out.warp_ms.push_back(out.last.warp_ms);
      out.upload_ms.push_back(out.last.upload_ms);
      out.submit_ms.push_back(out.last.submit_ms);
    }
    if (!sync) {
      out.gpu_ms = r.take_gpu_ms();  // waits for the last render
      out.frame_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / n);
      r.set_sync(true);
    }
    Frame fr = r.read();
    f.image = fr.image;
    f.coverage = fr.coverage;
    for (int v : out.last.views) f.source_views.push_back(r.source_camera(v).name);
  });
  f.name = camera.name;
  f.camera = camera;
  f.frame_ms = percentile(out.frame_ms, 0.5);
  f.cpu_ms = percentile(out.cpu_ms, 0.5);
  f.gpu_ms = percentile(out.gpu_ms, 0.5);
  f.warp_ms = percentile(out.warp_ms, 0.5);
  f.upload_ms = percentile(out.upload_ms, 0.5);
  f.submit_ms = percentile(out.submit_ms, 0.5);
  return out;
}

void RenderTally::add(const TimedFrame& f) {
  const auto append = [](std::vector<double>& to, const std::vector<double>& from) {
    to.insert(to.end(), from.begin(), from.end());
  };
  append(frame_ms, f.frame_ms);
  append(cpu_ms, f.cpu_ms);
  append(gpu_ms, f.gpu_ms);
  append(warp_ms, f.warp_ms);
  append(upload_ms, f.upload_ms);
  append(submit_ms, f.submit_ms);
  patches += f.last.patches;
  skipped += f.last.skipped;
  for (std::size_t k = 0; k < by_method.size(); ++k) by_method[k] += f.last.by_method[k];
}

data::RenderTiming RenderTally::timing(int warmup) const {
  data::RenderTiming t;
  t.frames = static_cast<int>(cpu_ms.size());
  t.warmup = warmup;
  t.synced = synced;
  t.gpu_clock = "GL_TIME_ELAPSED";
  t.frame_ms_median = percentile(frame_ms, 0.5);
  t.frame_ms_p95 = percentile(frame_ms, 0.95);
  t.frame_ms_mean = mean(frame_ms);
  t.cpu_ms_median = percentile(cpu_ms, 0.5);
  t.cpu_ms_p95 = percentile(cpu_ms, 0.95);
  t.gpu_ms_median = gpu_ms.empty() ? -1 : percentile(gpu_ms, 0.5);
  t.gpu_ms_p95 = gpu_ms.empty() ? -1 : percentile(gpu_ms, 0.95);
  t.warp_ms_median = percentile(warp_ms, 0.5);
  t.upload_ms_median = percentile(upload_ms, 0.5);
  t.submit_ms_median = percentile(submit_ms, 0.5);
  t.prepare_ms = prepared.wall_ms;
  t.prepare_ms_per_view = percentile(prepared.view_ms, 0.5);
  t.prepared_views = static_cast<int>(prepared.view_ms.size());
  return t;
}

json RenderTally::extra(NodeRenderer& nr, const RenderOptions& o, RenderMethod m) const {
  json e = {{"renderer", nr.thread().info().gl_renderer},
            {"options", options_json(o, m)},
            {"patches", patches},
            {"skipped", skipped},
            {"patches_by_method", {{"FPLAN", by_method[0]}, {"PLAN", by_method[1]}, {"SWARP", by_method[2]}}}};
  if (m == RenderMethod::ULR) e["proxy"] = nr.renderer().has_mesh() && o.proxy == Proxy::Mesh ? "mesh" : "superpixels";
  return e;
}

}  // namespace ibrflow::render_ibr::detail
