// ibr.scene.district: the procedural street repeated along X into a district
// of `blocks` blocks, photographed by a camera walking each block in turn;
// for scale tests (hundreds to thousands of views) the street node cannot
// hold (it keeps every view's render and matches every pair of views).
//
// Streaming: one view is rendered, written (image, truth) and handed to the
// windowed MVS (StreamingMvs) at a time, so memory holds a few renders
// whatever the number of views, and time is linear in views. Each block is
// the street of the base seed (its geometry and textures) moved kBlockLength
// further along X; its camera walk is street_path's with seed + block, so
// views of the blocks differ. Only the block a view belongs to is drawn: the
// next one starts kBlockLength away, outside the views' field of view.
#include "ibrflow/scene_synthetic/nodes.h"

#include "ibrflow/gl/gl.h"
#include "ibrflow/node.h"
#include "ibrflow/param_table.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <optional>

namespace ibrflow {
namespace {

using namespace ibrflow::scene_synthetic;

constexpr double kBlockLength = 40.0;  // m along X: the street's buildings span 30 m
constexpr int kMaxBlocks = 500;

struct DistrictParams {
  int blocks = 5;
  StreetSpec street;  // views = per block; seed, size, held-out rule
  MvsParams mvs;
  int mvs_window = 4;
};

const ParamTable<DistrictParams>& district_params() {
  using P = DistrictParams;
  static const auto t =
      ParamTable<P>()
          .number("blocks", &P::blocks, 1, kMaxBlocks, "blocks", "street blocks along X, 40 m apart")
          .number(
              "views", [](P& p) -> int& { return p.street.views; }, kMinViews, kMaxViews, "views per block",
              "views along each block's camera walk")
          .number(
              "heldout_every", [](P& p) -> int& { return p.street.heldout_every; }, 2, kMaxViews, "views",
              "within a block, every k-th view is held out (as ibr.scene.synthetic)")
          .number(
              "width", [](P& p) -> int& { return p.street.width; }, kMinSize, kMaxSize, "px", "image width")
          .number(
              "height", [](P& p) -> int& { return p.street.height; }, kMinSize, kMaxSize, "px", "image height")
          .number(
              "seed", [](P& p) -> std::uint32_t& { return p.street.seed; }, 0, 4294967295.0, "",
              "the street's seed; block b's camera walk uses seed + b")
          .number(
              "mvs_samples", [](P& p) -> double& { return p.mvs.sample_density; }, 0.0001, 1.0, "fraction of pixels",
              "candidate surface samples per pixel of each training view")
          .group("MVS")
          .number("mvs_window", &P::mvs_window, 1, 64, "views",
                  "a reference view is matched against this many training views on either side")
          .group("MVS");
  return t;
}

data::Camera moved(data::Camera c, double dx) {
  // X' = X + (dx, 0, 0): t' = t - R (dx, 0, 0).
  c.t -= c.R * Eigen::Vector3d(dx, 0, 0);
  return c;
}

void run(NodeContext& ctx) {
  DistrictParams p = district_params().read(ctx.params());
  p.mvs.seed = p.street.seed;
  check_street_spec(p.street);
  std::optional<Renderer> renderer;
  try {
    renderer.emplace(build_street(p.street));
  } catch (const gl::GlError& e) {
    throw NodeError(std::string("ibr.scene.district renders with headless OpenGL 4.5 (EGL): ") + e.what());
  }
  ctx.log().info("{}", renderer->gl_info().summary());
  ArtifactWriter& scene_out = ctx.output("scene");
  ArtifactWriter& heldout_out = ctx.output("heldout");
  TruthWriter truth(ctx.output("truth"));
  StreamingMvs mvs(p.mvs, p.mvs_window);
  data::Scene train, heldout;
  std::vector<int> train_views, heldout_views;
  const int total = p.blocks * p.street.views;
  for (int b = 0; b < p.blocks; ++b) {
    StreetSpec s = p.street;
    s.seed = p.street.seed + static_cast<std::uint32_t>(b);
    for (PathView v : street_path(s)) {
      ctx.check_cancel();
      ViewRender r = renderer->render(v.camera);  // drawn in the base block
      const int k = b * p.street.views + v.index;
      char name[24];
      std::snprintf(name, sizeof name, "view_%04d", k);
      v.camera = moved(v.camera, kBlockLength * b);
      v.camera.name = name;
      v.index = k;
      data::Scene& split = v.heldout ? heldout : train;
      const std::size_t i = split.cameras.size();
      data::write_scene_image(v.heldout ? heldout_out : scene_out, i, v.camera, r.rgb);
      split.cameras.push_back(v.camera);
      (v.heldout ? heldout_views : train_views).push_back(k);
      truth.add(v, static_cast<int>(i), r);
      if (!v.heldout) mvs.add(v.camera, std::move(r));
      ctx.progress(0.98 * (k + 1) / total, "rendered " + v.camera.name);
    }
  }
  mvs.finish();
  const MvsResult& m = mvs.result();
  const json info = {{"generator", "ibr.scene.district"},
                     {"seed", p.street.seed},
                     {"blocks", p.blocks},
                     {"views_per_block", p.street.views},
                     {"heldout_every", p.street.heldout_every},
                     {"block_length", kBlockLength},
                     {"mvs_window", p.mvs_window},
                     {"units", "m"},
                     {"materials", material_table()}};
  for (auto* s : {&train, &heldout}) {
    s->format = "synthetic";
    s->source = "ibr.scene.district seed " + std::to_string(p.street.seed);
    s->extra["synthetic"] = info;
  }
  train.points = m.points;
  train.extra["synthetic"]["split"] = "train";
  train.extra["synthetic"]["path_indices"] = train_views;
  train.extra["synthetic"]["mvs_stats"] = m.stats_json();
  heldout.extra["synthetic"]["split"] = "heldout";
  heldout.extra["synthetic"]["path_indices"] = heldout_views;
  write_mvs_labels(scene_out, m);
  const std::size_t points = m.points.size();
  data::write_scene_files(scene_out, std::move(train));
  data::write_scene_files(heldout_out, std::move(heldout));
  truth.finish("m");
  ctx.log().info("{} blocks: {} training + {} held-out views, {} MVS points", p.blocks, train_views.size(),
                 heldout_views.size(), points);
  ctx.progress(1.0, "written");
}

}  // namespace

void register_district_node(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.scene.district", 1)
          .label("Synthetic district")
          .category("scene")
          .doc("The synthetic street repeated into a district of `blocks` blocks 40 m apart along X, each walked by "
               "its own camera (street_path with seed + block), for scale tests of hundreds to thousands of views. "
               "Streams: each view is rendered, written and matched by a windowed MVS (mvs_window training views on "
               "either side) before the next, so memory stays flat and time grows linearly with views. No mesh; "
               "same outputs and material ids as ibr.scene.synthetic.")
          .output("scene", DataType::Scene,
                  "training views, MVS points with tracks; mvs_points.npy (int32 [N,3]: material, outlier, reference)")
          .output("heldout", DataType::Scene, "held-out views: cameras and images, no points")
          .output("truth", DataType::DepthMaps, "every view's depth, normals and materials (as ibr.scene.synthetic)")
          .params(district_params())
          .run(run)
          .build());
}

}  // namespace ibrflow
