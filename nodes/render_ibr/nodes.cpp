#include "ibrflow/render_ibr/nodes.h"

#include "ibrflow/render_ibr/node_session.h"
#include "ibrflow/render_ibr/view.h"

#include <spdlog/spdlog.h>

#include <string>

namespace ibrflow {
namespace {

using render_ibr::RenderMethod;

using render_ibr::type_id;

void run_render(NodeContext& ctx, RenderMethod method) {
  using namespace render_ibr::detail;
  const render_ibr::NodeParams np = params_of(ctx, render_ibr::node_param_table(method));
  const render_ibr::RenderOptions& o = np.options;
  const warp::Solver solver = np.solver;
  const std::string solver_name =
      render_ibr::uses_solver(method) ? std::string(warp::to_string(solver)) : std::string("none");
  const data::Scene scene = data::read_scene(ctx.input("scene"));
  const data::Scene novel = data::read_scene(ctx.input("cameras"));
  NodeRenderer nr(ctx, method, np, scene);
  record_gl(ctx, nr.thread());

  const std::lock_guard<std::mutex> alone(NodeRenderer::timing_alone());
  std::vector<data::RenderedFrame> frames;
  RenderTally tally;
  tally.synced = np.sync_frames;
  tally.prepared = nr.prepared();
  for (std::size_t i = 0; i < novel.cameras.size(); ++i) {
    ctx.check_cancel();
    const data::Camera& cam = novel.cameras[i];
    TimedFrame f = render_timed(nr, cam, method, solver, np.warmup, np.timing_frames, np.sync_frames);
    tally.add(f);
    frames.push_back(std::move(f.frame));
    ctx.progress(0.05 + 0.95 * static_cast<double>(i + 1) / static_cast<double>(novel.cameras.size()),
                 "rendered " + cam.name);
  }
  const data::RenderTiming timing = tally.timing(np.warmup);
  data::write_renders(ctx.output("renders"), std::string(render_ibr::to_string(method)), solver_name, frames, timing,
                      tally.extra(nr, o, method));
  ctx.log().info(
      "{}: {} frames, median {:.2f} ms (cpu {:.2f}: warp {:.2f}, upload {:.2f}, submit {:.2f}; gpu {:.2f}), p95 {:.2f} "
      "ms, prepare {:.1f} ms on {}",
      type_id(method), frames.size(), timing.frame_ms_median, timing.cpu_ms_median, timing.warp_ms_median,
      timing.upload_ms_median, timing.submit_ms_median, timing.gpu_ms_median, timing.frame_ms_p95, timing.prepare_ms,
      nr.thread().info().gl_renderer);
}

std::string doc_of(RenderMethod m) {
  const std::string common =
      " The k source views nearest the novel camera (centre distance, facing-away views left "
      "out) are drawn one layer each with their superpixels masked by the source ids (a ring of "
      "expand_px around each superpixel at a much lower weight fills cracks), blended per pixel "
      "with a soft z-test and ULR angle weights (SIBR penalty), and holes are filled by a GPU "
      "membrane solve. Timed renders of a camera are queued back to back (sync_frames waits for the GL "
      "after each): frame_ms is their wall time to the last one's completion per render, cpu_ms the CPU's "
      "part (warp: patches and SWARP solves; upload; submit), gpu_ms the GL's own time (GL_TIME_ELAPSED), "
      "prepare_ms the SWARP systems built once before the first frame; readback excluded.";
  switch (m) {
    case RenderMethod::FPLAN:
      return "FPLAN (Zitnick 2004, thesis 3.3.1): every superpixel as a fronto-parallel quad at "
             "its median (or synthesized) depth." +
             common;
    case RenderMethod::PLAN:
      return "PLAN (thesis 3.3.2): every superpixel with a valid RANSAC plane as that plane's "
             "quad; superpixels without one are not drawn." +
             common;
    case RenderMethod::SWARP:
      return "SWARP (Chaurasia 2013, thesis 3.3.3): every superpixel's grid mesh warped by least "
             "squares on its depth samples' re-projections plus the shape-preserving term, solved "
             "on the CPU per frame." +
             common;
    case RenderMethod::Selective:
      return "Selective IBR (thesis 3.5): every superpixel with the method its Bayesian label "
             "chose (FPLAN, PLAN or SWARP; none is not drawn), its blend weight scaled by the "
             "label probability (Eq. 3.18)." +
             common;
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
  // 3: unsynced timing with GPU timer queries and per-stage CPU times; the
  // producer record names the GL. FPLAN/PLAN quads grow by expand_px.
  NodeTypeBuilder b(type_id(method), 3);
  b.label(std::string(render_ibr::to_string(method)) + " renderer")
      .category("render")
      // A cluster job asks for a GPU; `submit --gpus auto` drops it where
      // the cluster has none, and EGL renders on the CPU.
      .resources({.cpus = 2, .memory_gb = 4, .gpus = 1, .minutes = 60})
      .exclusive()
      .timed()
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
      .view([method](const ViewRequest& r) {
        return render_ibr::make_render_view(r, method, render_ibr::node_param_table(method));
      })
      .run([method](NodeContext& ctx) { run_render(ctx, method); });
  return b.build();
}

}  // namespace

void register_render_ibr_nodes(Registry& registry) {
  for (RenderMethod m : render_ibr::kRenderMethods) registry.add(render_node(m));
}

}  // namespace ibrflow
