#include "ibrflow/depth_samples/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_samples/depth_samples.h"
#include "ibrflow/data/view_batches.h"
#include "ibrflow/data/view_merge.h"

#include <spdlog/spdlog.h>

namespace ibrflow {

const ParamTable<depth_samples::DepthSampleParams>& depth_samples::param_table() {
  using P = DepthSampleParams;
  static const auto t =
      ParamTable<P>()
          .choice("visibility", &P::visibility, {{"track", Visibility::Track}, {"project_all", Visibility::ProjectAll}},
                  "track: a point is used only in the views of its track; project_all: every "
                  "point in every view with no occlusion test, which gives foreground "
                  "superpixels the depth of background points behind them (ghosting)")
          .flag("use_mesh", &P::use_mesh, "add samples of the scene's mesh when it has one")
          .number("mesh_step", &P::mesh_step, 1, 1024, "px", "spacing of the mesh sample grid")
          .enabled_if("use_mesh", {true})
          .number("mesh_weight", &P::mesh_weight, 0.0, 1.0, "weight", "weight of mesh samples; points get 1")
          .enabled_if("use_mesh", {true})
          .number("min_depth", &P::min_depth, 1e-9, 1e6, "scene units",
                  "samples nearer than this are dropped; also the mesh's near clip plane");
  return t;
}

namespace {

using namespace ibrflow::depth_samples;

DepthSampleParams params_of(const NodeContext& ctx) { return depth_samples::param_table().read(ctx.params()); }

// The superpixels must be of this scene: same views, in order, same sizes.
void check_views(const data::Scene& scene, const Artifact& sp) {
  const int n = data::superpixel_view_count(sp);
  if (n != static_cast<int>(scene.cameras.size()))
    throw NodeError("input 'superpixels' has " + std::to_string(n) + " views but input 'scene' has " +
                    std::to_string(scene.cameras.size()) + " cameras; segment the same scene");
  for (int i = 0; i < n; ++i) {
    const data::SuperpixelViewInfo v = data::superpixel_view_info(sp, i);
    const data::Camera& c = scene.cameras[static_cast<std::size_t>(i)];
    if (v.name != c.name || v.width != c.width || v.height != c.height)
      throw NodeError("superpixel view " + std::to_string(i) + " is '" + v.name + "' " + std::to_string(v.width) + "x" +
                      std::to_string(v.height) + " but scene camera " + std::to_string(i) + " is '" + c.name + "' " +
                      std::to_string(c.width) + "x" + std::to_string(c.height) + "; segment the same scene");
  }
}

void run_samples(NodeContext& ctx) {
  const Artifact& sp = ctx.input("superpixels");
  const DepthSampleParams p = params_of(ctx);
  // A chunk needs only its own views' observations (check_views then
  // checks that the scene has these views).
  const auto range = ctx.item_range(data::superpixel_view_count(sp));
  const data::Scene scene =
      data::read_scene(ctx.input("scene"), {.mesh = p.use_mesh, .first_view = range.first, .end_view = range.second});
  check_views(scene, sp);
  const bool mesh = p.use_mesh && scene.mesh && !scene.mesh->faces.empty();
  // Without points or a mesh every superpixel would be "no depth": the chain
  // would run for minutes and render black frames. Say so instead.
  if (scene.points.empty() && !mesh)
    throw NodeError("input 'scene' has no 3D points" +
                    std::string(scene.mesh && p.use_mesh ? " and an empty mesh"
                                : p.use_mesh             ? " and no mesh"
                                                         : "") +
                    " (" + std::to_string(scene.cameras.size()) +
                    " cameras): depth samples come from reconstructed points. A NeRF capture or a "
                    "cameras-only model has none; reconstruct it first (ibr.scene.colmap), compute dense points "
                    "for its known cameras (ibr.mvs.patchmatch with min_depth and max_depth, then ibr.mvs.fuse), "
                    "or give a scene with points or a mesh (use_mesh)");
  const auto lists = points_per_view(scene, p.visibility);
  ArtifactWriter& w = ctx.output("depth_samples");
  data::DepthSampleWriter out(w);
  json per_view = json::array(), from_mesh = json::array(), frac = json::array();
  std::size_t samples = 0;
  long long superpixels = 0, with_three = 0;
  data::for_each_view_batched<data::DepthSampleView>(
      ctx, range, "sampled depth in",
      [&](int i) {
        const data::SuperpixelViewInfo info = data::superpixel_view_info(sp, i);
        const cv::Mat labels = data::read_superpixel_labels(sp, i);
        const cv::Mat depth =
            mesh ? rasterize_depth(*scene.mesh, scene.cameras[static_cast<std::size_t>(i)], p.min_depth) : cv::Mat();
        return samples_for_view(scene, i, lists[static_cast<std::size_t>(i)], labels, info.count, p, depth);
      },
      [&](int i, data::DepthSampleView v) {
        const SampleStats s = sample_stats(v);
        ctx.log().info("view {} '{}': {} samples ({} from the mesh), {:.1f} % of {} superpixels with >= 3", i, v.name,
                       s.samples, s.from_mesh, 100 * s.fraction_with_three(), s.superpixels);
        per_view.push_back(s.samples);
        from_mesh.push_back(s.from_mesh);
        frac.push_back(s.fraction_with_three());
        samples += s.samples;
        superpixels += s.superpixels;
        with_three += s.with_three;
        out.add(v);
      });
  out.finish();
  json& m = w.meta();
  m["visibility"] = ctx.param<std::string>("visibility");
  m["mesh_used"] = mesh;
  m["samples_per_view"] = per_view;
  m["mesh_samples_per_view"] = from_mesh;
  m["fraction_with_3_samples_per_view"] = frac;
  m["fraction_with_3_samples"] =
      superpixels > 0 ? static_cast<double>(with_three) / static_cast<double>(superpixels) : 0.0;
  m["mean_samples_per_superpixel"] =
      superpixels > 0 ? static_cast<double>(samples) / static_cast<double>(superpixels) : 0.0;
}

// The chunks' samples as one run over every view writes them; the shares
// from the samples themselves, summed as run_samples sums them.
void merge_samples(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
  long long superpixels = 0, with_three = 0;
  std::size_t samples = 0;
  for (const auto& c : chunks) {
    for (const auto& v : data::read_depth_samples(c.at("depth_samples"))) {
      const SampleStats s = sample_stats(v);
      samples += s.samples, superpixels += s.superpixels, with_three += s.with_three;
    }
  }
  ArtifactWriter& w = ctx.output("depth_samples");
  data::merge_view_sets(w, chunks, "depth_samples", "depth_samples.json");
  w.meta()["fraction_with_3_samples"] =
      superpixels > 0 ? static_cast<double>(with_three) / static_cast<double>(superpixels) : 0.0;
  w.meta()["mean_samples_per_superpixel"] =
      superpixels > 0 ? static_cast<double>(samples) / static_cast<double>(superpixels) : 0.0;
}

NodeType samples_node() {
  return NodeTypeBuilder("ibr.depth.samples", 1)
      .label("Depth samples")
      .category("selective")
      .doc(
          "Projects the scene's MVS points into each view where they are visible (the "
          "views of their track, as PMVS visibility in the thesis) and assigns each to the "
          "superpixel under it (camera Z, weight 1). With a mesh, adds samples of its "
          "front-most surface (CPU z-buffer of the view) on a regular grid, so no superpixel "
          "takes the depth of a surface hidden behind it. Meta: samples per view, fraction "
          "of superpixels with >= 3 samples (the rest need depth synthesis), mean samples "
          "per superpixel.")
      .input("scene", DataType::Scene, "cameras, points with tracks and optional mesh")
      .input("superpixels", DataType::Superpixels, "segmentation of the same scene's views")
      .output("depth_samples", DataType::DepthSamples,
              "per-view samples: superpixel, x, y (px), depth (camera Z), weight, flags")
      .params(depth_samples::param_table())
      .run(run_samples)
      .chunked({.items = [](const InputMap& in,
                            const json&) { return data::superpixel_view_count(*in.at("superpixels").front()); },
                .block = 8,
                .merge = merge_samples,
                .doc = "views",
                .same_items_as = "superpixels"})
      .build();
}

}  // namespace

void register_depth_samples_nodes(Registry& registry) { registry.add(samples_node()); }

}  // namespace ibrflow
