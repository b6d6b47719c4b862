#include "ibrflow/render_mixed/nodes.h"

#include "ibrflow/render_ibr/node_session.h"
#include "ibrflow/render_mixed/sources.h"
#include "ibrflow/render_mixed/view.h"

#include <spdlog/spdlog.h>

#include <map>
#include <memory>

namespace ibrflow {

const ParamTable<render_mixed::MixedParams>& render_mixed::param_table() {
  using P = MixedParams;
  static const auto t =
      ParamTable<P>()
          .embed(
              render_ibr::node_param_table(render_ibr::RenderMethod::Selective),
              [](P & p) -> auto& { return p.background; }, "")
          .choice("car", &P::car, {{"ulr", CarPass::Ulr}, {"selective", CarPass::Selective}},
                  "ulr: the cars' superpixels are dropped from the selective background and each car is drawn by "
                  "ULR on its mesh over it (thesis §4.5); selective: no substitution, the baseline of Fig. 4.14")
          .group("Cars")
          .choice("car_mesh", &P::car_mesh,
                  {{"morphed", CarMesh::Morphed}, {"aligned", CarMesh::Aligned}, {"initial", CarMesh::Initial}},
                  "the car's proxy: the morphed hull (ibr.mesh.morph; the aligned model where an object has "
                  "none), the aligned stock model, or the stock model at its initial pose (Fig. 4.15)")
          .group("Cars")
          .enabled_if("car", {"ulr"})
          .number("car_views", &P::car_views, 1, 16, "views", "source views ULR blends per car pixel")
          .group("Cars")
          .enabled_if("car", {"ulr"})
          .number("car_cover", &P::car_cover, 0.0, 1.0, "fraction",
                  "a source superpixel with at least this share of its pixels on a car is not drawn in the "
                  "background (0: any superpixel the car touches)")
          .group("Cars")
          .enabled_if("car", {"ulr"})
          .number("car_margin_px", &P::car_margin_px, 0, 64, "px",
                  "the cars' projected masks in the source views grow by this before dropping superpixels, "
                  "for a pose a few pixels off")
          .group("Cars")
          .enabled_if("car", {"ulr"})
          .text("name", &P::name,
                "the run's name in renders.json and the report (e.g. 'Mixed far'); empty: Mixed, Mixed_aligned, "
                "Mixed_initial or Selective by car and car_mesh");
  return t;
}

std::string render_mixed::run_name(const MixedParams& p) {
  if (!p.name.empty()) return p.name;
  if (p.car == CarPass::Selective) return "Selective";
  switch (p.car_mesh) {
    case CarMesh::Morphed:
      return "Mixed";
    case CarMesh::Aligned:
      return "Mixed_aligned";
    case CarMesh::Initial:
      return "Mixed_initial";
  }
  return "Mixed";
}

namespace {

using namespace render_mixed;
using render_ibr::RenderMethod;
namespace ri = render_ibr::detail;

// The two passes' frame times per timed render, summed (one render of the
// background and one of the cars per frame).
void add_pass(ri::TimedFrame& to, const ri::TimedFrame& car) {
  const auto add = [](std::vector<double>& a, const std::vector<double>& b) {
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) a[i] += b[i];
  };
  add(to.frame_ms, car.frame_ms);
  add(to.cpu_ms, car.cpu_ms);
  add(to.gpu_ms, car.gpu_ms);
  add(to.warp_ms, car.warp_ms);
  add(to.upload_ms, car.upload_ms);
  add(to.submit_ms, car.submit_ms);
  data::RenderedFrame& f = to.frame;
  f.frame_ms = ri::percentile(to.frame_ms, 0.5);
  f.cpu_ms = ri::percentile(to.cpu_ms, 0.5);
  f.gpu_ms = ri::percentile(to.gpu_ms, 0.5);
  f.warp_ms = ri::percentile(to.warp_ms, 0.5);
  f.upload_ms = ri::percentile(to.upload_ms, 0.5);
  f.submit_ms = ri::percentile(to.submit_ms, 0.5);
  composite(f.image, f.coverage, car.frame.image, car.frame.coverage);
}

void run_mixed(NodeContext& ctx) {
  MixedParams p;
  try {
    p = param_table().read(ctx.params());
    render_ibr::check_options(p.background.options);
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  const render_ibr::NodeParams& np = p.background;
  const data::Scene novel = data::read_scene(ctx.input("cameras"));
  std::vector<render_ibr::SourceInput> sources = ri::read_node_sources(ctx, RenderMethod::Selective);
  std::vector<PosedCar> cars;
  if (p.car == CarPass::Ulr)
    cars = read_cars(ctx.input("poses"), ctx.has_input("database") ? &ctx.input("database") : nullptr, p.car_mesh);
  int fallback = 0;
  for (const auto& c : cars) fallback += c.fallback;
  if (fallback)
    ctx.log().warn("{} of {} cars have no morphed mesh: their aligned stock models stand in", fallback, cars.size());

  // The background's sources without the cars' superpixels.
  std::vector<render_ibr::SourceInput> background = sources;
  const json dropped = drop_cars(background, cars, p, [&] { ctx.check_cancel(); });
  long dropped_total = 0;
  for (const auto& [view, n] : dropped.items()) dropped_total += n.get<long>();
  const data::TriMesh proxy = merged(cars);
  ri::NodeRenderer bg(ctx, RenderMethod::Selective, np, std::move(background), nullptr);
  std::unique_ptr<ri::NodeRenderer> car;
  render_ibr::NodeParams cp = np;
  cp.options = car_options(p);
  if (!cars.empty()) car = std::make_unique<ri::NodeRenderer>(ctx, RenderMethod::ULR, cp, std::move(sources), &proxy);
  ri::record_gl(ctx, bg.thread());

  const std::lock_guard<std::mutex> alone(ri::NodeRenderer::timing_alone());
  std::vector<data::RenderedFrame> frames;
  ri::RenderTally tally;
  tally.synced = np.sync_frames;
  tally.prepared = bg.prepared();
  for (std::size_t i = 0; i < novel.cameras.size(); ++i) {
    ctx.check_cancel();
    const data::Camera& cam = novel.cameras[i];
    ri::TimedFrame f =
        ri::render_timed(bg, cam, RenderMethod::Selective, np.solver, np.warmup, np.timing_frames, np.sync_frames);
    if (car)
      add_pass(f,
               ri::render_timed(*car, cam, RenderMethod::ULR, np.solver, np.warmup, np.timing_frames, np.sync_frames));
    tally.add(f);
    frames.push_back(std::move(f.frame));
    ctx.progress(0.05 + 0.95 * static_cast<double>(i + 1) / static_cast<double>(novel.cameras.size()),
                 "rendered " + cam.name);
  }
  const data::RenderTiming timing = tally.timing(np.warmup);
  json extra = tally.extra(bg, np.options, RenderMethod::Selective);
  json names = json::array();
  for (const auto& c : cars) names.push_back(c.name);
  extra["mixed"] = {{"car", p.car == CarPass::Ulr ? "ulr" : "selective"},
                    {"car_mesh", p.car_mesh == CarMesh::Morphed   ? "morphed"
                                 : p.car_mesh == CarMesh::Aligned ? "aligned"
                                                                  : "initial"},
                    {"cars", names},
                    {"fallback_cars", fallback},
                    {"car_views", p.car_views},
                    {"car_cover", p.car_cover},
                    {"car_margin_px", p.car_margin_px},
                    {"dropped_superpixels", dropped},
                    {"dropped_total", dropped_total}};
  data::write_renders(ctx.output("renders"), run_name(p), std::string(warp::to_string(np.solver)), frames, timing,
                      extra);
  ctx.log().info("{}: {} frames, {} cars, {} source superpixels dropped; median {:.2f} ms on {}", run_name(p),
                 frames.size(), cars.size(), dropped_total, timing.frame_ms_median, bg.thread().info().gl_renderer);
}

NodeType mixed_node() {
  return NodeTypeBuilder("ibr.render.mixed", 1)
      .label("Mixed renderer (cars by ULR)")
      .category("render")
      .resources({.cpus = 2, .memory_gb = 4, .gpus = 1, .minutes = 60})  // as ibr.render.*: a GPU where there is one
      .exclusive()
      .timed()
      .doc(
          "Object substitution at render time (thesis §4.5), in three passes: (1) the selective background "
          "(ibr.render.selective, same params) from source views whose superpixels covered by a posed car "
          "(car_cover of their pixels under its projected mask, grown by car_margin_px) are labelled none, so "
          "the car's bad reconstruction is not drawn and the hole is filled; (2) each car by ULR (Buehler 2001) "
          "on its mesh, the morphed hull by default (car_mesh), blending the car_views best source views per "
          "pixel with the mesh's own depth as the visibility test; (3) the car composited over the background "
          "where ULR covered it. car=selective renders without substitution (Fig. 4.14's baseline), "
          "car_mesh=initial the stock model at its initial pose (Fig. 4.15). frame_ms is the sum of both "
          "passes' timed renders (the composite on the CPU is not timed). No posed car: the background pass "
          "alone. Cars are drawn in front of the background: an occluder between the camera and a car is lost. "
          "Its view (ibrflow view, the editor) shows the modes Mixed, Background, Cars and Selective.")
      .input("scene", DataType::Scene, "the training scene: source cameras and images")
      .input("cameras", DataType::Scene, "cameras to render (e.g. the held-out views); images ignored")
      .input("superpixels", DataType::Superpixels, "segmentation of the training views")
      .input("depth_samples", DataType::DepthSamples, "real and synthesized depth samples")
      .input("planes", DataType::Planes, "per-superpixel planes and median depths")
      .input("labels", DataType::Labels, "per-superpixel method labels and probabilities")
      .input("poses", DataType::ObjectPoses, "the cars' poses: ibr.mesh.morph's (morphed meshes) or ibr.pose.align's")
      .input("database", DataType::ModelDatabase,
             "optional: the CAD models, for car_mesh aligned/initial and objects without a morphed mesh", false)
      .output("renders", DataType::Renders, "rendered frames, coverage masks and frame times")
      .params(param_table())
      .view([](const ViewRequest& r) { return make_mixed_view(r); })
      .run(run_mixed)
      .build();
}

}  // namespace

void register_render_mixed_nodes(Registry& registry) { registry.add(mixed_node()); }

}  // namespace ibrflow
