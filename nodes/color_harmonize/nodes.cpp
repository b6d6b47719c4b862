#include "ibrflow/color_harmonize/nodes.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <map>

namespace ibrflow::color_harmonize {
namespace {

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const HarmonizeOptions o = param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  std::vector<cv::Mat> images;
  for (const auto& c : scene.cameras) {
    ctx.check_cancel();
    images.push_back(read_input("scene", [&] { return data::read_scene_image(sa, c); }));
  }
  ctx.progress(0.3, "fitting the colour maps");
  HarmonizeResult r;
  try {
    r = harmonize(scene, images, o);
  } catch (const std::invalid_argument& e) {
    throw NodeError(std::string("input 'scene': ") + e.what());
  }
  if (r.points == 0)
    ctx.log().warn("no reconstructed point is seen by 2 views inside their images: every view keeps its colours");
  data::Metrics m;
  data::MetricsTable& t = m.table("views");
  t.columns = {"view",     "points",   "fitted",   "gain_r",        "gain_g",       "gain_b",
               "offset_r", "offset_g", "offset_b", "spread_before", "spread_after", "note"};
  std::vector<cv::Mat> out;
  int fitted = 0;
  const bool local = o.local && o.enabled;
  if (local && !ctx.has_input("superpixels"))
    throw NodeError("param 'local' needs input 'superpixels' (a segmentation of this scene's views)");
  std::map<std::string, int> sp_index;
  if (local)
    sp_index = read_input("superpixels", [&] { return data::superpixel_view_index(ctx.input("superpixels")); });
  long corrected_total = 0;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    const ViewMap& vm = r.maps[i];
    fitted += vm.fitted;
    if (!vm.fitted && o.enabled) ctx.log().warn("view '{}' {}", scene.cameras[i].name, vm.note);
    out.push_back(apply_map(images[i], vm));
    if (local && vm.fitted) {
      const auto sp = sp_index.find(scene.cameras[i].name);
      if (sp == sp_index.end()) throw NodeError("input 'superpixels' has no view '" + scene.cameras[i].name + "'");
      const cv::Mat labels =
          read_input("superpixels", [&] { return data::read_superpixel_labels(ctx.input("superpixels"), sp->second); });
      int corrected = 0;
      try {
        out.back() = local_refine(out.back(), labels, r.residuals[i], o, &corrected);
      } catch (const std::invalid_argument& e) {
        throw NodeError("view '" + scene.cameras[i].name + "': " + e.what());
      }
      corrected_total += corrected;
    }
    t.rows.push_back({scene.cameras[i].name, vm.points, vm.fitted, vm.rgb[0].gain, vm.rgb[1].gain, vm.rgb[2].gain,
                      vm.rgb[0].offset, vm.rgb[1].offset, vm.rgb[2].offset, r.before.per_view[i], r.after.per_view[i],
                      vm.note});
  }
  // With the local correction the spread after is measured on the images.
  if (local) r.after = measure_spread(scene, out, o.window);
  m.set("spread_before", r.before.mean);
  m.set("spread_after", r.after.mean);
  if (local) m.set("superpixels_corrected", static_cast<double>(corrected_total));
  m.set("spread_before_p95", r.before.p95);
  m.set("spread_after_p95", r.after.p95);
  m.set("views_fitted", fitted);
  m.set("points", static_cast<double>(r.points));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per_view = scene.cameras.empty() ? 0.0 : seconds / static_cast<double>(scene.cameras.size());
  m.set("seconds_per_view", per_view);
  ctx.progress(0.7, "writing the harmonized images");
  data::write_scene(ctx.output("scene"), scene, out);
  ArtifactWriter& w = ctx.output("metrics");
  data::write_metrics(w, m);
  w.meta()["color"] = {
      {"spread_before", r.before.mean},  {"spread_after", r.after.mean}, {"spread_before_p95", r.before.p95},
      {"spread_after_p95", r.after.p95}, {"views_fitted", fitted},       {"views", scene.cameras.size()},
      {"seconds_per_view", per_view}};
  ctx.log().info(
      "{} of {} views fitted from {} points; multi-view colour difference {:.2f} -> {:.2f} levels (p95 "
      "{:.1f} -> {:.1f}); {:.3f} s per view",
      fitted, scene.cameras.size(), r.points, r.before.mean, r.after.mean, r.before.p95, r.after.p95, per_view);
}

}  // namespace

const ParamTable<HarmonizeOptions>& param_table() {
  using O = HarmonizeOptions;
  static const auto t =
      ParamTable<O>()
          .flag("enabled", &O::enabled,
                "false: the images pass unchanged and the spread is still measured (a graph input can turn the "
                "node off)")
          .flag("affine", &O::affine, "fit y = a x + b per channel instead of the thesis' y = a x")
          .number("min_points", &O::min_points, 2, 1000000, "points",
                  "a view seeing fewer reconstructed points (also seen by another view) keeps its colours")
          .number("huber", &O::huber, 0.1, 255.0, "levels",
                  "residuals beyond this are down-weighted (occlusions, specular highlights)")
          .number("iterations", &O::iterations, 1, 100, "", "reweighting rounds of the robust fit")
          .number("max_gain", &O::max_gain, 1.01, 100.0, "",
                  "a fitted gain outside [1/max_gain, max_gain] is refused as degenerate")
          .number("window", &O::window, 0, 8, "px", "colours are the mean of the (2 window + 1)^2 pixels at a point")
          .number("rounds", &O::rounds, 1, 20, "",
                  "1: the thesis' single fit; more: refit to the medians of the harmonized colours (views at the "
                  "ends of a path come out consistent)")
          .flag("local", &O::local,
                "after the global maps, a correction per superpixel from its points, smoothed along the image's "
                "edges (joint bilateral; the thesis' proposed extension after Okura et al. 2015); needs input "
                "'superpixels'")
          .group("Local")
          .number("local_min_points", &O::local_min_points, 1, 100000, "points",
                  "points a superpixel needs for its own correction")
          .group("Local")
          .number("local_max_gain", &O::local_max_gain, 1.001, 10.0, "", "a local gain is clamped to [1/x, x]")
          .group("Local")
          .number("local_sigma_color", &O::local_sigma_color, 0.1, 255.0, "levels",
                  "range of the joint bilateral filter: the correction stops at edges this strong")
          .group("Local")
          .number("local_sigma_space", &O::local_sigma_space, 0.0, 10000.0, "px",
                  "reach of the joint bilateral filter; 0: the superpixels' mean size")
          .group("Local");
  return t;
}

void register_color_harmonize_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.color.harmonize", 1)
          .label("Harmonize colours")
          .category("scene")
          .doc("Exposure and white balance that differ between photos (thesis App. C): each image is mapped, per "
               "channel, into the median colour space of the reconstructed points, by a linear (or affine) map "
               "fitted by robust least squares from the colours the view shows at the points it sees to their "
               "median over all views that see them. Views with too few points keep their colours and say so. "
               "Output: the scene with harmonized images (the originals untouched), and the maps and the "
               "multi-view colour difference before and after (mean and p95, per view; meta 'color' for "
               "report.json color.*). Drops in after any scene source with points. With 'local' (the thesis' "
               "proposed extension, after Okura et al. 2015), a correction per superpixel from its points follows, "
               "smoothed by a joint bilateral filter guided by the image; the spread after is then measured on the "
               "corrected images (at the points the correction was fitted on).")
          .input("scene", DataType::Scene, "the views and their reconstructed points (with tracks)")
          .input("superpixels", DataType::Superpixels, "optional, with 'local': a segmentation of the views", false)
          .output("scene", DataType::Scene, "the same scene, images harmonized")
          .output("metrics", DataType::Metrics,
                  "spread_before/after (levels), p95, views_fitted; table 'views': gains, offsets, spreads, notes")
          .params(param_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::color_harmonize
