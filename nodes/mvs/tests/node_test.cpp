// ibr.mvs.patchmatch through the registry and executor on the synthetic
// street: its depth maps read back as DepthMaps and agree with the truth
// where they are confident; bad scenes are refused by name.
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/node.h"
#include "ibrflow/mvs/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

struct Street {
  test::Runtime rt;
  Street() {
    register_scene_synthetic_nodes(rt.registry());
    register_mvs_nodes(rt.registry());
  }
  Graph graph(json mvs_params) {
    Graph g;
    g.id = "mvs";
    g.base_dir = rt.dir();
    g.nodes = {
        node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}}),
        node("mvs", "ibr.mvs.patchmatch", std::move(mvs_params)), node("fuse", "ibr.mvs.fuse"),
        node("score", "ibr.eval.depth")};
    g.links = {link("street.scene -> mvs.scene"), link("street.scene -> fuse.scene"),
               link("mvs.depth_maps -> fuse.depth_maps"), link("mvs.depth_maps -> score.depth_maps"),
               link("street.truth -> score.truth")};
    return g;
  }
};

// One run of the chain for the tests that read it.
struct Chain {
  Street s;
  RunResult r;
  Chain() { r = s.rt.run(s.graph({{"scale", 0.5}})); }
};
Chain& chain() {
  static Chain c;
  return c;
}

}  // namespace

static void DepthAgreesWithTheTruthMostWhereItsCostIsLow() {
  Street& s = chain().s;
  const RunResult& r = chain().r;
  ASSERT_TRUE(r.ok()) << r.find("mvs")->error;
  const Artifact a = s.rt.output(r, "mvs", "depth_maps");
  const data::Truth mvs = data::read_truth(a, {true, true, false, false});
  const data::Truth truth = data::read_truth(s.rt.output(r, "street", "truth"), {true, false, false, false});
  ASSERT_EQ(mvs.views.size(), 8U) << "every training view";
  long pixels = 0, within = 0, low = 0, low_within = 0;
  for (std::size_t i = 0; i < mvs.views.size(); ++i) {
    const data::TruthView& v = mvs.views[i];
    const data::TruthView* t = nullptr;
    for (const auto& tv : truth.views)
      if (tv.name == v.name) t = &tv;
    ASSERT_NE(t, nullptr) << v.name;
    ASSERT_EQ(v.camera.width, 160) << "the matching scale";
    char cost_file[32];
    std::snprintf(cost_file, sizeof cost_file, "%04zu.cost.npy", i);
    const data::NpyArray cost = data::read_npy(a.dir() / cost_file);
    ASSERT_EQ(cost.shape, (std::vector<std::size_t>{120, 160}));
    const auto* c = reinterpret_cast<const float*>(cost.bytes.data());
    for (int y = 0; y < v.depth.rows; ++y)
      for (int x = 0; x < v.depth.cols; ++x) {
        const float truth_z = t->depth.at<float>(2 * y + 1, 2 * x + 1);
        if (!(truth_z > 0)) continue;  // the sky
        const bool ok = std::abs(v.depth.at<float>(y, x) / truth_z - 1) < 0.02;
        ++pixels;
        within += ok;
        if (c[y * 160 + x] < 0.3) ++low, low_within += ok;
      }
  }
  const double all = static_cast<double>(within) / pixels, confident = static_cast<double>(low_within) / low;
  std::cout << "within 2 %: " << all << " of all, " << confident << " of the " << static_cast<double>(low) / pixels
            << " with cost < 0.3\n";
  EXPECT_GT(all, 0.5);
  EXPECT_GT(confident, all + 0.05) << "the cost says where the depth is right";
  EXPECT_GT(static_cast<double>(low) / pixels, 0.3);
}

TEST(MvsNode, AHalfGivenDepthRangeIsRefusedByName) {
  Street s;
  const RunResult r = s.rt.run(s.graph({{"min_depth", 1.0}}));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.find("mvs")->error.find("min_depth"), std::string::npos) << r.find("mvs")->error;
}

static void FusedPointsAreManyMoreThanTheSparseOnesAndOnTheSurface() {
  Street& s = chain().s;
  const RunResult& r = chain().r;
  ASSERT_TRUE(r.ok()) << r.find("fuse")->error;
  const data::Scene sparse = data::read_scene(s.rt.output(r, "street", "scene"));
  const data::Scene dense = data::read_scene(s.rt.output(r, "fuse", "scene"));
  EXPECT_EQ(dense.cameras.size(), sparse.cameras.size());
  EXPECT_EQ(dense.extra.value("points_source", std::string()), "ibr.mvs.fuse");
  EXPECT_GT(dense.points.size(), 2 * sparse.points.size()) << sparse.points.size() << " sparse";
  const data::Truth truth = data::read_truth(s.rt.output(r, "street", "truth"), {true, false, false, false});
  long checked = 0, on_surface = 0;
  for (const auto& p : dense.points) {
    ASSERT_GE(p.track.size(), 2U);
    const data::Camera& c = dense.cameras.at(static_cast<std::size_t>(p.track[0].view));
    for (const auto& tv : truth.views) {
      if (tv.name != c.name) continue;
      const int x = static_cast<int>(p.track[0].xy.x()), y = static_cast<int>(p.track[0].xy.y());
      const float z = tv.depth.at<float>(std::clamp(y, 0, tv.depth.rows - 1), std::clamp(x, 0, tv.depth.cols - 1));
      if (!(z > 0)) break;
      ++checked;
      on_surface += std::abs(c.to_camera(p.X).z() / z - 1) < 0.02;
    }
  }
  ASSERT_GT(checked, 1000);
  const double share = static_cast<double>(on_surface) / checked;
  std::cout << dense.points.size() << " fused points, " << share << " within 2 % of the true depth\n";
  EXPECT_GT(share, 0.85);
}

TEST(MvsNode, DefaultsAreTheOptionsStructs) {
  Street s;
  test::expect_struct_defaults(s.rt.registry(), "ibr.mvs.patchmatch", mvs::patchmatch_param_table());
  test::expect_struct_defaults(s.rt.registry(), "ibr.mvs.fuse", mvs::fuse_param_table());
}

// A capture with cameras but no points (a NeRF transforms.json, a cameras-only
// model): the stereo runs on its known cameras given a depth range, and the
// fused points are what the selective chain then samples.
TEST(MvsNode, CamerasWithoutPointsGetDensePointsGivenADepthRange) {
  Street s;
  s.rt.registry().add(NodeTypeBuilder("test.strip_points", 1)
                          .input("scene", DataType::Scene, "")
                          .output("scene", DataType::Scene, "")
                          .run([](NodeContext& ctx) {
                            const Artifact& a = ctx.input("scene");
                            data::Scene sc = data::read_scene(a);
                            std::vector<cv::Mat> images;
                            for (const auto& c : sc.cameras) images.push_back(data::read_scene_image(a, c));
                            sc.points.clear();
                            data::write_scene(ctx.output("scene"), std::move(sc), images);
                          })
                          .build());
  Graph g;
  g.id = "nerf_like";
  g.base_dir = s.rt.dir();
  g.nodes = {
      node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 160}, {"height", 120}}),
      node("strip", "test.strip_points"),
      node("mvs", "ibr.mvs.patchmatch", {{"scale", 0.5}, {"min_depth", 1.0}, {"max_depth", 100.0}}),
      node("fuse", "ibr.mvs.fuse")};
  g.links = {link("street.scene -> strip.scene"), link("strip.scene -> mvs.scene"), link("strip.scene -> fuse.scene"),
             link("mvs.depth_maps -> fuse.depth_maps")};
  const RunResult r = s.rt.run(g);
  ASSERT_TRUE(r.ok()) << r.find("mvs")->error << r.find("fuse")->error;
  EXPECT_TRUE(data::read_scene(s.rt.output(r, "strip", "scene")).points.empty());
  EXPECT_GT(data::read_scene(s.rt.output(r, "fuse", "scene")).points.size(), 500U);
  // Without the range there is nothing to draw depths from: refused by name.
  g.nodes[2] = node("mvs", "ibr.mvs.patchmatch", {{"scale", 0.5}});
  const RunResult bad = s.rt.run(g);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.find("mvs")->error.find("sees fewer than 10 sparse points: set min_depth and max_depth"),
            std::string::npos)
      << bad.find("mvs")->error;
}

static void DepthMetricsPerMaterialCountEverySurfacePixelOnce() {
  Street& s = chain().s;
  const RunResult& r = chain().r;
  ASSERT_TRUE(r.ok()) << r.find("score")->error;
  const data::Metrics m = data::read_metrics(s.rt.output(r, "score", "metrics"));
  const data::MetricsTable* t = m.find_table("depth_per_material");
  ASSERT_NE(t, nullptr);
  double sum = 0;
  for (const auto& row : t->rows) {
    const std::string name = row[0].get<std::string>();
    std::cout << name << ": " << row[1] << " px, completeness " << row[2] << ", within 1 % " << row[3]
              << ", within 5 % " << row[4] << "\n";
    if (name != "all") sum += row[1].get<double>();
    EXPECT_LE(row[3].get<double>(), row[4].get<double>()) << name;
  }
  EXPECT_EQ(sum, *m.get("depth.all.pixels"));
  EXPECT_LT(*m.get("depth.all.pixels"), 8.0 * 160 * 120) << "the sky has no surface to score";
  EXPECT_GT(*m.get("depth.all.pixels"), 0.5 * 8 * 160 * 120);
  // Stereo on the synthetic street is right on matte facades and wrong on
  // glass, whose look changes with the view (the simulated MVS assumes it).
  EXPECT_GT(*m.get("depth.facade.within_5pct"), *m.get("depth.car_window.within_5pct") + 0.1);
  EXPECT_GT(*m.get("depth.all.completeness"), 0.5);
}

// One test for the checks that share the chain's run: ctest runs each test in its own process, so separate tests would
// run the chain once each.
TEST(MvsNode, OnTheSyntheticStreet) {
  {
    SCOPED_TRACE("DepthAgreesWithTheTruthMostWhereItsCostIsLow");
    DepthAgreesWithTheTruthMostWhereItsCostIsLow();
  }
  {
    SCOPED_TRACE("FusedPointsAreManyMoreThanTheSparseOnesAndOnTheSurface");
    FusedPointsAreManyMoreThanTheSparseOnesAndOnTheSurface();
  }
  {
    SCOPED_TRACE("DepthMetricsPerMaterialCountEverySurfacePixelOnce");
    DepthMetricsPerMaterialCountEverySurfacePixelOnce();
  }
}
