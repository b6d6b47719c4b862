// ibr.scene.triangulate through the registry and executor: the synthetic
// street's cameras without its points get points on its true surface; a
// NeRF capture (transforms.json, no points) runs into depth samples; bad
// scenes are refused by name.
#include "ibrflow/data/scene.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/node.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow/scene_triangulate/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <functional>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

// A node that rewrites its input scene: what a test needs that no real
// node makes (a capture without points, cameras at one centre).
NodeType edit_scene_node(std::string type, std::function<void(data::Scene&)> edit) {
  return NodeTypeBuilder(std::move(type), 1)
      .input("scene", DataType::Scene, "")
      .output("scene", DataType::Scene, "")
      .run([edit](NodeContext& ctx) {
        const Artifact& a = ctx.input("scene");
        data::Scene sc = data::read_scene(a);
        std::vector<cv::Mat> images;
        for (const auto& c : sc.cameras) images.push_back(data::read_scene_image(a, c));
        edit(sc);
        images.resize(sc.cameras.size());  // an edit may drop cameras (from the end)
        data::write_scene(ctx.output("scene"), std::move(sc), images);
      })
      .build();
}

struct Street {
  test::Runtime rt;
  Street() {
    register_scene_synthetic_nodes(rt.registry());
    scene_triangulate::register_scene_triangulate_nodes(rt.registry());
    rt.registry().add(edit_scene_node("test.strip_points", [](data::Scene& s) { s.points.clear(); }));
  }
  Graph graph(json triangulate_params = json::object(), bool strip = true) {
    Graph g;
    g.id = "triangulate";
    g.base_dir = rt.dir();
    g.nodes = {
        node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}}),
        node("strip", "test.strip_points"), node("tri", "ibr.scene.triangulate", std::move(triangulate_params))};
    g.links = {link("street.scene -> strip.scene"),
               link(strip ? "strip.scene -> tri.scene" : "street.scene -> tri.scene")};
    return g;
  }
};

const data::TruthView* view_named(const data::Truth& t, const std::string& name) {
  for (const auto& v : t.views)
    if (v.name == name) return &v;
  return nullptr;
}

}  // namespace

TEST(TriangulateNode, CamerasWithoutPointsGetPointsOnTheTrueSurface) {
  Street s;
  const RunResult r = s.rt.run(s.graph());
  ASSERT_TRUE(r.ok()) << r.find("tri")->error;
  const Artifact out = s.rt.output(r, "tri", "scene");
  const data::Scene scene = data::read_scene(out);
  EXPECT_EQ(scene.extra.value("points_source", ""), "ibr.scene.triangulate");
  EXPECT_TRUE(out.meta().at("triangulated").get<bool>());
  ASSERT_GT(scene.points.size(), 300U);
  const data::Truth truth = data::read_truth(s.rt.output(r, "street", "truth"), {true, false, false, false});
  // Every observation's depth against the true depth at its pixel or, at
  // a depth edge (where features sit), one of the pixels next to it.
  long observations = 0, within_1pct = 0, within_5pct = 0, no_truth = 0, off_two = 0, off_more = 0;
  double error_sum = 0;
  for (const auto& p : scene.points) {
    EXPECT_GE(p.track.size(), 2U);
    error_sum += p.error;
    for (const auto& ob : p.track) {
      const data::Camera& c = scene.cameras[static_cast<std::size_t>(ob.view)];
      const data::TruthView* tv = view_named(truth, c.name);
      ASSERT_NE(tv, nullptr) << c.name;
      const int x = static_cast<int>(std::floor(ob.xy.x())), y = static_cast<int>(std::floor(ob.xy.y()));
      ASSERT_TRUE(x >= 0 && y >= 0 && x < tv->depth.cols && y < tv->depth.rows);
      const double z = c.to_camera(p.X).z();
      double best = std::numeric_limits<double>::infinity();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, tv->depth.cols - 1), yy = std::clamp(y + dy, 0, tv->depth.rows - 1);
          const double zt = tv->depth.at<float>(yy, xx);
          if (zt > 0) best = std::min(best, std::abs(z - zt) / zt);
        }
      if (!std::isfinite(best)) {
        ++no_truth;
        continue;
      }
      if (best > 0.05) ++(p.track.size() == 2 ? off_two : off_more);
      ++observations;
      within_1pct += best <= 0.01;
      within_5pct += best <= 0.05;
    }
  }
  const double share1 = static_cast<double>(within_1pct) / static_cast<double>(observations);
  const double share5 = static_cast<double>(within_5pct) / static_cast<double>(observations);
  const double mean_error = error_sum / static_cast<double>(scene.points.size());
  std::cout << "[ figures ] " << scene.points.size() << " points, " << observations << " observations: " << 100 * share1
            << " % within 1 % of the true depth, " << 100 * share5 << " % within 5 %, mean reprojection " << mean_error
            << " px; " << no_truth << " observations over no true surface (sky); off by > 5 %: " << off_two
            << " in 2-view tracks, " << off_more << " in longer ones\n";
  EXPECT_GT(share1, 0.9);
  EXPECT_GT(share5, 0.95);
  EXPECT_LT(mean_error, 1.0);
}

TEST(TriangulateNode, AScenesOwnPointsPassThroughUnlessAlways) {
  Street s;
  const RunResult kept = s.rt.run(s.graph(json::object(), false));
  ASSERT_TRUE(kept.ok()) << kept.find("tri")->error;
  const data::Scene in = data::read_scene(s.rt.output(kept, "street", "scene"));
  const Artifact out = s.rt.output(kept, "tri", "scene");
  const data::Scene same = data::read_scene(out);
  EXPECT_FALSE(out.meta().at("triangulated").get<bool>());
  ASSERT_EQ(same.points.size(), in.points.size());
  EXPECT_EQ(same.points.front().X, in.points.front().X);

  const RunResult replaced = s.rt.run(s.graph({{"when", "always"}}, false));
  ASSERT_TRUE(replaced.ok()) << replaced.find("tri")->error;
  const data::Scene fresh = data::read_scene(s.rt.output(replaced, "tri", "scene"));
  EXPECT_EQ(fresh.extra.value("points_source", ""), "ibr.scene.triangulate");
  EXPECT_NE(fresh.points.size(), in.points.size());
}

TEST(TriangulateNode, ANerfCaptureRunsIntoDepthSamples) {
  Street s;
  register_scene_import_nodes(s.rt.registry());
  register_segment_slic_nodes(s.rt.registry());
  register_depth_samples_nodes(s.rt.registry());
  // The street's training views written as a NeRF capture: images and a
  // transforms.json, no points.
  Graph street;
  street.id = "street";
  street.base_dir = s.rt.dir();
  street.nodes = {
      node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}})};
  const RunResult made = s.rt.run(street);
  ASSERT_TRUE(made.ok());
  const Artifact sa = s.rt.output(made, "street", "scene");
  const data::Scene scene = data::read_scene(sa);
  const fs::path capture = s.rt.dir() / "capture";
  fs::create_directories(capture);
  for (const auto& c : scene.cameras) {
    fs::path file = capture / c.name;
    if (!file.has_extension()) file += ".png";  // transforms.json's file_path may leave it out
    ASSERT_TRUE(cv::imwrite(file.string(), data::read_scene_image(sa, c))) << file;
  }
  scene_import::export_nerf(scene, capture / "transforms.json");

  Graph g;
  g.id = "nerf";
  g.base_dir = s.rt.dir();
  g.nodes = {node("import", "ibr.scene.import", {{"path", capture.string()}}), node("tri", "ibr.scene.triangulate"),
             node("slic", "ibr.segment.slic", {{"count", 200}}), node("samples", "ibr.depth.samples")};
  g.links = {link("import.scene -> tri.scene"), link("tri.scene -> slic.scene"), link("tri.scene -> samples.scene"),
             link("slic.superpixels -> samples.superpixels")};
  const RunResult r = s.rt.run(g);
  ASSERT_TRUE(r.ok()) << r.find("tri")->error << r.find("samples")->error;
  EXPECT_TRUE(data::read_scene(s.rt.output(r, "import", "scene")).points.empty());
  EXPECT_GT(data::read_scene(s.rt.output(r, "tri", "scene")).points.size(), 300U);

  // Without the triangulation the samples node refuses the capture by name.
  g.nodes.erase(g.nodes.begin() + 1);
  g.links = {link("import.scene -> slic.scene"), link("import.scene -> samples.scene"),
             link("slic.superpixels -> samples.superpixels")};
  const RunResult bare = s.rt.run(g);
  ASSERT_FALSE(bare.ok());
  EXPECT_NE(bare.find("samples")->error.find("points"), std::string::npos) << bare.find("samples")->error;
}

TEST(TriangulateNode, ScenesWithoutABaselineOrWithOneViewAreRefusedByName) {
  Street s;
  s.rt.registry().add(edit_scene_node("test.one_centre", [](data::Scene& sc) {
    sc.points.clear();
    const Eigen::Vector3d c0 = sc.cameras[0].centre();
    for (auto& c : sc.cameras) c.t = -c.R * c0;
  }));
  s.rt.registry().add(edit_scene_node("test.one_view", [](data::Scene& sc) {
    sc.points.clear();
    sc.cameras.resize(1);
  }));
  Graph g = s.graph();
  g.nodes[1] = node("strip", "test.one_centre");
  const RunResult r = s.rt.run(g);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("tri")->error.find("no baseline"), std::string::npos) << r.find("tri")->error;
  g.nodes[1] = node("strip", "test.one_view");
  const RunResult one = s.rt.run(g);
  ASSERT_FALSE(one.ok());
  EXPECT_NE(one.find("tri")->error.find("1 view(s)"), std::string::npos) << one.find("tri")->error;
}
