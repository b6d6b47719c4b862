#include "ibrflow/render_ibr/nodes.h"

#include "ibrflow/data/renders.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_ibr/sources.h"
#include "ibrflow/render_ibr/view.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <numeric>
#include <string>

namespace ibrflow {
namespace {

using render_ibr::RenderMethod;

using render_ibr::type_id;

render_ibr::NodeParams params_of(const NodeContext& ctx, RenderMethod method) {
  try {
    return render_ibr::node_params(method, ctx.params());
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

// The training views with their segmentation, geometry and labels.
std::vector<render_ibr::SourceInput> read_sources(NodeContext& ctx, RenderMethod method) {
  render_ibr::SourceArtifacts in;
  in.scene = &ctx.input("scene");
  in.superpixels = &ctx.input("superpixels");
  in.depth_samples = &ctx.input("depth_samples");
  in.planes = &ctx.input("planes");
  if (method == RenderMethod::Selective) {
    if (!ctx.has_input("labels"))
      throw NodeError("input 'labels' is required by " + type_id(method) +
                      ": link the labelling node's labels output");
    in.labels = &ctx.input("labels");
  }
  try {
    return render_ibr::read_sources(in, [&] { ctx.check_cancel(); });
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

json options_json(const render_ibr::RenderOptions& o, RenderMethod m) {
  json j = {{"views", o.views},           {"expand_px", o.warp.expand_px},
            {"ring_weight", o.ring_weight}, {"synthetic_blend", o.synthetic_blend},
            {"depth_epsilon", o.depth_epsilon}, {"front_trust", o.front_trust},
            {"hole_fill", o.hole_fill}};
  if (render_ibr::uses_solver(m)) {
    j["grid"] = o.warp.grid;
    j["shape_weight"] = o.warp.shape_weight;
    j["synthetic_weight"] = o.warp.synthetic_weight;
  }
  if (m == RenderMethod::Selective) j["use_probability"] = o.use_probability;
  return j;
}

void run_render(NodeContext& ctx, RenderMethod method) {
  const render_ibr::NodeParams np = params_of(ctx, method);
  const render_ibr::RenderOptions& o = np.options;
  const warp::Solver solver = np.solver;
  const std::string solver_name =
      render_ibr::uses_solver(method) ? std::string(warp::to_string(solver)) : std::string("none");
  const int timing_frames = np.timing_frames;
  const int warmup = np.warmup;
  const data::Scene scene = data::read_scene(ctx.input("scene"));
  const data::Scene novel = data::read_scene(ctx.input("cameras"));
  std::vector<render_ibr::SourceInput> sources = read_sources(ctx, method);
  ctx.progress(0.05, "read " + std::to_string(sources.size()) + " source views");

  gl::RenderThread& rt = gl::RenderThread::shared();
  std::unique_ptr<render_ibr::Renderer> r;
  // GL errors and bad geometry become node errors; the renderer dies on the
  // render thread whatever happens.
  auto on_gl = [&](auto&& fn) {
    try {
      rt.run(fn);
    } catch (const gl::GlError& e) {
      throw NodeError(std::string("OpenGL: ") + e.what());
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
  };
  struct Release {
    gl::RenderThread& rt;
    std::unique_ptr<render_ibr::Renderer>& r;
    ~Release() {
      if (r) rt.run([&] { r.reset(); });
    }
  } release{rt, r};
  const data::TriMesh* mesh = scene.mesh ? &*scene.mesh : nullptr;
  on_gl([&] {
    r = std::make_unique<render_ibr::Renderer>(std::move(sources), o, mesh);
    if (render_ibr::uses_solver(method)) r->prepare(solver);
  });

  // Frame times only compare when each renderer is timed alone: renderers
  // share the GL thread (llvmpipe: the CPU cores) and the TBB pool of the
  // patch builds. The node is exclusive, so its run starts nothing beside
  // it; this lock covers two runs in one process (the editor).
  static std::mutex timing_alone;
  const std::lock_guard<std::mutex> alone(timing_alone);
  std::vector<data::RenderedFrame> frames;
  std::vector<double> frame_ms, cpu_ms, gpu_ms;
  long patches = 0, skipped = 0;
  std::array<long, warp::kMethods> by_method{};
  const int repeats = std::max(1, timing_frames);
  for (std::size_t i = 0; i < novel.cameras.size(); ++i) {
    ctx.check_cancel();
    const data::Camera& cam = novel.cameras[i];
    data::RenderedFrame f;
    std::vector<double> mine;
    on_gl([&] {
      for (int w = 0; w < warmup; ++w) r->render(cam, method, solver);
      render_ibr::FrameStats st;
      for (int t = 0; t < repeats; ++t) {
        st = r->render(cam, method, solver);
        mine.push_back(st.frame_ms);
        cpu_ms.push_back(st.cpu_ms);
        gpu_ms.push_back(st.gpu_ms);
      }
      render_ibr::Frame fr = r->read();
      f.image = fr.image;
      f.coverage = fr.coverage;
      for (int v : st.views) f.source_views.push_back(r->source_camera(v).name);
      patches += st.patches;
      skipped += st.skipped;
      for (std::size_t k = 0; k < by_method.size(); ++k) by_method[k] += st.by_method[k];
    });
    f.name = cam.name;
    f.camera = cam;
    f.frame_ms = percentile(mine, 0.5);
    frame_ms.insert(frame_ms.end(), mine.begin(), mine.end());
    frames.push_back(std::move(f));
    ctx.progress(0.05 + 0.95 * static_cast<double>(i + 1) / static_cast<double>(novel.cameras.size()),
                 "rendered " + cam.name);
  }
  data::RenderTiming timing;
  timing.frames = static_cast<int>(frame_ms.size());
  timing.warmup = warmup;
  timing.frame_ms_median = percentile(frame_ms, 0.5);
  timing.frame_ms_p95 = percentile(frame_ms, 0.95);
  timing.frame_ms_mean = mean(frame_ms);
  timing.cpu_ms_median = percentile(cpu_ms, 0.5);
  timing.gpu_ms_median = percentile(gpu_ms, 0.5);
  json extra = {{"renderer", rt.info().gl_renderer},
                {"options", options_json(o, method)},
                {"patches", patches},
                {"skipped", skipped},
                {"patches_by_method",
                 {{"FPLAN", by_method[0]}, {"PLAN", by_method[1]}, {"SWARP", by_method[2]}}}};
  if (method == RenderMethod::ULR)
    extra["proxy"] = r->has_mesh() && o.proxy == render_ibr::Proxy::Mesh ? "mesh" : "superpixels";
  data::write_renders(ctx.output("renders"), std::string(render_ibr::to_string(method)), solver_name,
                      frames, timing, extra);
  ctx.log().info("{}: {} frames, median {:.2f} ms (cpu {:.2f}, gpu {:.2f}), p95 {:.2f} ms on {}",
                 type_id(method), frames.size(), timing.frame_ms_median, timing.cpu_ms_median,
                 timing.gpu_ms_median, timing.frame_ms_p95, rt.info().gl_renderer);
}

std::string doc_of(RenderMethod m) {
  const std::string common =
      " The k source views nearest the novel camera (centre distance, facing-away views left "
      "out) are drawn one layer each with their superpixels masked by the source ids (a ring of "
      "expand_px around each superpixel at a much lower weight fills cracks), blended per pixel "
      "with a soft z-test and ULR angle weights (SIBR penalty), and holes are filled by a GPU "
      "membrane solve. Frame times are the whole render (CPU patches and solves, upload, draws, "
      "glFinish), readback excluded.";
  switch (m) {
    case RenderMethod::FPLAN:
      return "FPLAN (Zitnick 2004, thesis 3.3.1): every superpixel as a fronto-parallel quad at "
             "its median (or synthesized) depth." + common;
    case RenderMethod::PLAN:
      return "PLAN (thesis 3.3.2): every superpixel with a valid RANSAC plane as that plane's "
             "quad; superpixels without one are not drawn." + common;
    case RenderMethod::SWARP:
      return "SWARP (Chaurasia 2013, thesis 3.3.3): every superpixel's grid mesh warped by least "
             "squares on its depth samples' re-projections plus the shape-preserving term, solved "
             "on the CPU per frame." + common;
    case RenderMethod::Selective:
      return "Selective IBR (thesis 3.5): every superpixel with the method its Bayesian label "
             "chose (FPLAN, PLAN or SWARP; none is not drawn), its blend weight scaled by the "
             "label probability (Eq. 3.18)." + common;
    case RenderMethod::ULR:
      return "ULR (Buehler 2001, SIBR ulr_v3 per pixel): the proxy (the scene mesh, or the k "
             "nearest views' fronto-parallel superpixels: the synthesized depth) is rendered into "
             "the novel view; each pixel's point is projected into every source view, tested "
             "against that view's own proxy depth, and the best k by penalty (angle + 0.1 x "
             "relative resolution) blended with weights 1 - p / p_k. Hole filling as the others.";
  }
  return {};
}

NodeType render_node(RenderMethod method) {
  // 2: half-float hole filling with fewer fine sweeps; SWARP's fold guard
  // and depth outlier filter. Renders differ from version 1's.
  NodeTypeBuilder b(type_id(method), 2);
  b.label(std::string(render_ibr::to_string(method)) + " renderer")
      .category("render")
      .exclusive()
      .doc(doc_of(method))
      .input("scene", DataType::Scene, "the training scene: source cameras, images, optional mesh")
      .input("cameras", DataType::Scene, "cameras to render (e.g. the held-out views); images ignored")
      .input("superpixels", DataType::Superpixels, "segmentation of the training views")
      .input("depth_samples", DataType::DepthSamples, "real and synthesized depth samples")
      .input("planes", DataType::Planes, "per-superpixel planes and median depths");
  if (method == RenderMethod::Selective)
    b.input("labels", DataType::Labels, "per-superpixel method labels and probabilities");
  b.output("renders", DataType::Renders, "rendered frames, coverage masks and frame times")
      .params(render_ibr::node_param_table(method))
      .view(render_ibr::make_render_view)
      .run([method](NodeContext& ctx) { run_render(ctx, method); });
  return b.build();
}

}  // namespace

void register_render_ibr_nodes(Registry& registry) {
  for (auto m : {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP,
                 RenderMethod::Selective, RenderMethod::ULR})
    registry.add(render_node(m));
}

}  // namespace ibrflow
