// ibr.eval.plane_depth: how far the depth the selective renderers draw (each
// superpixel's plane, thesis 3.3) is from a synthetic scene's truth, per
// material. What a geometry change upstream (the floor plane, thesis App. A;
// depth correction, ch. 5) buys where it acts: the ground's billboards of
// Fig. 5.2 show up as the ground material's error.
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_errors/evaluate.h"
#include "ibrflow/depth_errors/proxy_depth.h"
#include "ibrflow/node.h"
#include "ibrflow/param_table.h"
#include "ibrflow/read_input.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace ibrflow::depth_errors {
namespace {

struct PlaneDepthParams {
  double tolerance = 0.05;
};

const ParamTable<PlaneDepthParams>& plane_depth_table() {
  static const auto t = ParamTable<PlaneDepthParams>().number(
      "tolerance", &PlaneDepthParams::tolerance, 1e-4, 1.0, "fraction",
      "a pixel whose depth is within this fraction of the true depth counts as right (within)");
  return t;
}

// Relative errors of one material; `missing` counts true surface pixels the
// planes give no depth.
struct Errors {
  std::vector<float> rel;
  long missing = 0;
};

json summary(Errors e, double tolerance) {
  const long n = static_cast<long>(e.rel.size()), total = n + e.missing;
  json j = {{"pixels", total}, {"covered", total ? static_cast<double>(n) / static_cast<double>(total) : 0.0}};
  if (n == 0) {
    j["median_rel_error"] = nullptr, j["within"] = 0.0;
    return j;
  }
  const long within =
      std::count_if(e.rel.begin(), e.rel.end(), [&](float r) { return r <= static_cast<float>(tolerance); });
  std::nth_element(e.rel.begin(), e.rel.begin() + n / 2, e.rel.end());
  j["median_rel_error"] = e.rel[static_cast<std::size_t>(n / 2)];
  // Of every true surface pixel: one the planes miss is not right either.
  j["within"] = static_cast<double>(within) / static_cast<double>(total);
  return j;
}

void run(NodeContext& ctx) {
  const PlaneDepthParams p = plane_depth_table().read(ctx.params());
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(ctx.input("scene")); });
  const std::vector<data::PlaneView> planes =
      read_input("planes", [&] { return data::read_planes(ctx.input("planes")); });
  const Artifact& spa = ctx.input("superpixels");
  const std::map<std::string, int> sp_index =
      read_input("superpixels", [&] { return data::superpixel_view_index(spa); });
  const data::Truth truth = read_input("truth", [&] {
    return data::read_truth(ctx.input("truth"), {.depth = true, .normal = false, .material = true});
  });
  std::map<std::string, const data::TruthView*> truth_of;
  for (const auto& t : truth.views) truth_of[t.name] = &t;
  std::map<std::string, const data::Camera*> camera_of;
  for (const auto& c : scene.cameras) camera_of[c.name] = &c;
  std::map<int, Errors> by_material;
  Errors all;
  int views = 0;
  for (const auto& pv : planes) {
    ctx.check_cancel();
    const auto c = camera_of.find(pv.name);
    const auto sp = sp_index.find(pv.name);
    if (c == camera_of.end()) throw NodeError("input 'planes' has view '" + pv.name + "', which 'scene' lacks");
    if (sp == sp_index.end()) throw NodeError("input 'superpixels' has no view '" + pv.name + "'");
    const auto t = truth_of.find(pv.name);
    if (t == truth_of.end()) continue;
    const cv::Mat labels = read_input("superpixels", [&] { return data::read_superpixel_labels(spa, sp->second); });
    const cv::Mat z = plane_depth(*c->second, *c->second, labels, pv, true);
    ++views;
    const cv::Mat& T = t->second->depth;
    const cv::Mat& M = t->second->material;
    for (int y = 0; y < z.rows; ++y)
      for (int x = 0; x < z.cols; ++x) {
        const float tz = truth_at(T, x, y, z.cols, z.rows);
        if (!(tz > 0)) continue;  // sky: no true depth to compare with
        const int mat = M.empty() ? 0
                                  : M.at<std::uint8_t>(std::min(y * M.rows / z.rows, M.rows - 1),
                                                       std::min(x * M.cols / z.cols, M.cols - 1));
        Errors& e = by_material[mat];
        const float d = z.at<float>(y, x);
        if (d > 0) {
          const float rel = std::abs(d - tz) / tz;
          e.rel.push_back(rel), all.rel.push_back(rel);
        } else {
          ++e.missing, ++all.missing;
        }
      }
  }
  if (views == 0) throw NodeError("no view of input 'planes' is in input 'truth' (matched by name)");
  data::Metrics m;
  data::MetricsTable& table = m.table("materials");
  table.columns = {"material", "pixels", "covered", "median_rel_error", "within"};
  json meta = json::object();
  auto add = [&](const std::string& name, Errors e) {
    const json s = summary(std::move(e), p.tolerance);
    table.rows.push_back({name, s["pixels"], s["covered"], s["median_rel_error"], s["within"]});
    for (const char* k : {"covered", "median_rel_error", "within"})
      if (s[k].is_number()) {
        m.set(name + "_" + k, s[k].get<double>());
        meta[name + "_" + k] = s[k];
      }
  };
  for (auto& [id, e] : by_material) {
    const auto it = truth.materials.find(id);
    add(it != truth.materials.end() ? it->second : "material_" + std::to_string(id), std::move(e));
  }
  add("all", std::move(all));
  m.set("views", views);
  meta["views"] = views;
  ArtifactWriter& w = ctx.output("metrics");
  data::write_metrics(w, m);
  w.meta()["plane_depth"] = meta;
  ctx.log().info("{} views; all pixels within {:.0f} %: {:.3f}", views, 100 * p.tolerance,
                 meta.value("all_within", 0.0));
}

}  // namespace

void register_plane_depth_eval_node(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.eval.plane_depth", 1)
          .label("Score plane depth")
          .category("eval")
          .doc("The depth the selective renderers draw at the training views (each pixel from its "
               "superpixel's plane, else its median depth; synthesized superpixels included) against a "
               "synthetic scene's truth, per material: the share of true surface pixels with a depth "
               "(covered), the median relative error of those, and the share within `tolerance` of the "
               "truth (a pixel with no depth counts as wrong). Sky pixels are left out. Metrics "
               "<material>_within etc. and the table 'materials'; meta plane_depth, which ibr.eval.report writes as "
               "report.json plane_depth.*.")
          .input("scene", DataType::Scene, "the training views")
          .input("superpixels", DataType::Superpixels, "their superpixels")
          .input("planes", DataType::Planes, "their planes (ibr.geometry.planes)")
          .input("truth", DataType::DepthMaps, "the scene's truth (ibr.scene.synthetic, ibr.scene.assets)")
          .output("metrics", DataType::Metrics, "per material: covered, median_rel_error, within")
          .params(plane_depth_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::depth_errors
