// ibr.eval.depth: the stereo's depth maps against a synthetic scene's truth,
// per material, so a benchmark says what real stereo gets right where the
// simulated MVS is only assumed to.
#include "ibrflow/mvs/nodes.h"

#include "maps.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <map>

namespace ibrflow {

const ParamTable<mvs::DepthEvalOptions>& mvs::depth_eval_param_table() {
  using P = DepthEvalOptions;
  static const auto t = ParamTable<P>().number("max_cost", &P::max_cost, 0.0, 10.0, "1 - NCC",
                                               "a pixel counts as having depth when its cost is at most this "
                                               "(ibr.mvs.fuse's max_cost)");
  return t;
}

mvs::DepthScore mvs::score_depth(const std::vector<MapView>& maps, const data::Truth& truth,
                                 const DepthEvalOptions& o) {
  DepthScore s;
  const auto add = [&](const std::string& name, bool has, double rel) {
    DepthCounts& c = s.by_material[name];
    ++c.pixels;
    if (!has) return;
    ++c.with_depth;
    c.within_1pct += rel < 0.01;
    c.within_5pct += rel < 0.05;
  };
  for (const MapView& m : maps) {
    const data::TruthView* t = nullptr;
    for (const auto& v : truth.views)
      if (v.name == m.camera.name) t = &v;
    if (!t || t->depth.empty()) continue;
    // The maps are at the matching scale: each pixel compares with the truth
    // pixel under its centre.
    const double sx = static_cast<double>(t->depth.cols) / m.depth.cols;
    const double sy = static_cast<double>(t->depth.rows) / m.depth.rows;
    for (int y = 0; y < m.depth.rows; ++y)
      for (int x = 0; x < m.depth.cols; ++x) {
        const int tx = std::min(t->depth.cols - 1, static_cast<int>((x + 0.5) * sx));
        const int ty = std::min(t->depth.rows - 1, static_cast<int>((y + 0.5) * sy));
        const float z = t->depth.at<float>(ty, tx);
        if (!(z > 0)) continue;  // the sky: no surface to find
        const float d = m.depth.at<float>(y, x);
        const bool has = d > 0 && (m.cost.empty() || m.cost.at<float>(y, x) <= o.max_cost);
        const double rel = std::abs(d / z - 1.0);
        std::string name = "unknown";
        if (!t->material.empty()) {
          const auto it = truth.materials.find(t->material.at<std::uint8_t>(ty, tx));
          if (it != truth.materials.end()) name = it->second;
        }
        add(name, has, rel);
        add("all", has, rel);
      }
  }
  return s;
}

namespace {

double share(long n, long of) { return of > 0 ? static_cast<double>(n) / static_cast<double>(of) : 0.0; }

NodeType depth_eval_node() {
  return NodeTypeBuilder("ibr.eval.depth", 1)
      .label("Stereo depth metrics")
      .category("evaluation")
      .doc(
          "Scores ibr.mvs.patchmatch's depth maps against a synthetic scene's truth (ibr.scene.synthetic, "
          "ibr.scene.assets), per material and over all surface pixels (the sky left out): completeness, the "
          "share of pixels with a depth whose cost is at most max_cost; accuracy, the shares of those within 1 % "
          "and 5 % of the true depth. metrics.json: depth.<material>.completeness, .within_1pct, .within_5pct, "
          ".pixels; table depth_per_material.")
      .input("depth_maps", DataType::DepthMaps, "the stereo's maps (ibr.mvs.patchmatch)")
      .input("truth", DataType::DepthMaps, "the scene's true depth and materials, every view by name")
      .output("metrics", DataType::Metrics, "depth.* values and the per-material table")
      .params(mvs::depth_eval_param_table())
      .run([](NodeContext& ctx) {
        const auto o = mvs::depth_eval_param_table().read(ctx.params());
        const data::Truth truth = read_input("truth", [&] {
          return data::read_truth(ctx.input("truth"), {true, false, true, false});
        });
        std::vector<data::Camera> cameras;
        for (const auto& v : truth.views) cameras.push_back(v.camera);
        const std::vector<mvs::MapView> maps = mvs::read_maps(ctx.input("depth_maps"), cameras);
        const mvs::DepthScore s = mvs::score_depth(maps, truth, o);
        if (s.by_material.empty())
          throw NodeError(
              "input 'truth' shares no view with surface pixels with input 'depth_maps': score the "
              "stereo of the same scene");
        data::Metrics m;
        data::MetricsTable& t = m.table("depth_per_material");
        t.columns = {"material", "pixels", "completeness", "within_1pct", "within_5pct"};
        for (const auto& [name, c] : s.by_material) {
          const double complete = share(c.with_depth, c.pixels), w1 = share(c.within_1pct, c.with_depth),
                       w5 = share(c.within_5pct, c.with_depth);
          m.set("depth." + name + ".pixels", static_cast<double>(c.pixels));
          m.set("depth." + name + ".completeness", complete);
          m.set("depth." + name + ".within_1pct", w1);
          m.set("depth." + name + ".within_5pct", w5);
          t.rows.push_back({name, c.pixels, complete, w1, w5});
          ctx.log().info("{}: {} px, completeness {:.3f}, within 1 % {:.3f}, within 5 % {:.3f}", name, c.pixels,
                         complete, w1, w5);
        }
        data::write_metrics(ctx.output("metrics"), m);
      })
      .build();
}

}  // namespace

void mvs::register_depth_eval_node(Registry& registry) { registry.add(depth_eval_node()); }

}  // namespace ibrflow
