// ibr.depth.samples (after ibr.segment.slic) through the real executor.
#include "ibrflow/depth_samples/nodes.h"

#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_samples/depth_samples.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/scene_source.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

// Two cameras in front of a wall of points at z = 4; a mesh quad covers the
// wall when `with_mesh`.
data::Scene wall(bool with_mesh, int points_side = 12) {
  data::Scene s;
  s.format = "test";
  for (int i = 0; i < 2; ++i) {
    data::Camera c;
    c.name = "cam" + std::to_string(i);
    c.width = 72, c.height = 54, c.fx = c.fy = 60, c.cx = 36, c.cy = 27;
    c.t = Eigen::Vector3d(-0.5 * i, 0, 0);
    s.cameras.push_back(c);
  }
  for (int y = 0; y < points_side; ++y)
    for (int x = 0; x < points_side; ++x) {
      data::ScenePoint p;
      p.X = {-2.0 + 4.0 * x / points_side, -1.5 + 3.0 * y / points_side, 4.0};
      for (int v = 0; v < 2; ++v) {
        Eigen::Vector2d px;
        if (s.cameras[static_cast<std::size_t>(v)].project(p.X, px)) p.track.push_back({v, px});
      }
      s.points.push_back(p);
    }
  if (with_mesh) {
    data::TriMesh m;
    m.vertices = {{-3, -3, 4}, {3, -3, 4}, {3, 3, 4}, {-3, 3, 4}};
    m.faces = {{0, 1, 2}, {0, 2, 3}};
    s.mesh = m;
  }
  return s;
}

class SamplesNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_segment_slic_nodes(rt.registry());
    register_depth_samples_nodes(rt.registry());
    for (const bool mesh : {false, true})
      test::register_scene_source(rt.registry(), mesh ? "test.wall_mesh" : "test.wall", [mesh] {
        auto s = wall(mesh);
        return std::pair{s, test::grey_images(s)};
      });
    test::register_scene_source(rt.registry(), "test.no_points", [] {
      auto s = wall(false, 0);
      return std::pair{s, test::grey_images(s)};
    });
    test::register_scene_source(rt.registry(), "test.other", [] {
      auto s = wall(false);
      s.cameras.pop_back();
      for (auto& p : s.points) std::erase_if(p.track, [](const data::Observation& o) { return o.view > 0; });
      return std::pair{s, test::grey_images(s)};
    });
  }
  // scene -> slic -> samples, with superpixels optionally from another scene.
  Graph graph(const std::string& scene, json params, const std::string& sp_scene = {}) {
    Graph g;
    g.id = "test";
    g.base_dir = rt.dir();
    g.nodes = {node("scene", scene), node("slic", "ibr.segment.slic", {{"count", 30}}),
               node("samples", "ibr.depth.samples", std::move(params))};
    g.links = {link("scene.scene -> samples.scene"), link("slic.superpixels -> samples.superpixels")};
    if (sp_scene.empty()) {
      g.links.push_back(link("scene.scene -> slic.scene"));
    } else {
      g.nodes.push_back(node("other", sp_scene));
      g.links.push_back(link("other.scene -> slic.scene"));
    }
    return g;
  }
  std::string error(const RunResult& r, const std::string& n) { return r.find(n) ? r.find(n)->error : "?"; }
  test::Runtime rt;
};

}  // namespace

TEST_F(SamplesNode, EveryParamIsDocumented) {
  const NodeType* t = rt.registry().find("ibr.depth.samples");
  ASSERT_NE(t, nullptr);
  for (const auto& p : t->params) {
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Float) {
      EXPECT_TRUE(p.min && p.max) << p.name;
      EXPECT_FALSE(p.unit.empty()) << p.name;
    }
  }
  // Params named once: the descriptor's defaults are DepthSampleParams{}'s.
  EXPECT_EQ(depth_samples::param_table().write(depth_samples::DepthSampleParams{}), t->default_params());
}

TEST_F(SamplesNode, PointSamplesMatchTheAlgorithm) {
  const RunResult r = rt.run(graph("test.wall", json::object()));
  ASSERT_TRUE(r.ok()) << error(r, "samples") << error(r, "slic");
  const Artifact a = rt.output(r, "samples", "depth_samples");
  const auto views = data::read_depth_samples(a);
  ASSERT_EQ(views.size(), 2u);
  const data::Scene s = wall(false);
  const Artifact sp = rt.output(r, "slic", "superpixels");
  const auto lists = depth_samples::points_per_view(s, depth_samples::Visibility::Track);
  std::size_t total = 0;
  for (int v = 0; v < 2; ++v) {
    const auto want =
        depth_samples::samples_for_view(s, v, lists[static_cast<std::size_t>(v)], data::read_superpixel_labels(sp, v),
                                        data::superpixel_view_info(sp, v).count, {});
    const auto& got = views[static_cast<std::size_t>(v)];
    EXPECT_EQ(got.name, "cam" + std::to_string(v));
    ASSERT_EQ(got.samples.size(), want.samples.size());
    ASSERT_FALSE(got.samples.empty());
    for (std::size_t k = 0; k < got.samples.size(); ++k) {
      EXPECT_EQ(got.samples[k].superpixel, want.samples[k].superpixel);
      EXPECT_NEAR(got.samples[k].depth, want.samples[k].depth, 1e-9);
    }
    total += got.samples.size();
  }
  const json& m = a.meta();
  EXPECT_EQ(m.at("samples_per_view").size(), 2u);
  EXPECT_EQ(m.at("mesh_used"), false);
  EXPECT_GT(m.at("mean_samples_per_superpixel").get<double>(), 0.0);
  const double f = m.at("fraction_with_3_samples").get<double>();
  EXPECT_TRUE(f >= 0 && f <= 1) << f;
  EXPECT_EQ(m.at("samples_total"), total);
}

TEST_F(SamplesNode, MeshAddsFrontSurfaceSamples) {
  const RunResult r = rt.run(graph("test.wall_mesh", {{"mesh_step", 3}}));
  ASSERT_TRUE(r.ok()) << error(r, "samples");
  const Artifact a = rt.output(r, "samples", "depth_samples");
  EXPECT_EQ(a.meta().at("mesh_used"), true);
  std::size_t mesh = 0;
  for (const auto& v : data::read_depth_samples(a))
    for (const auto& s : v.samples) {
      EXPECT_NEAR(s.depth, 4.0, 1e-9);  // points and mesh are on the same wall
      mesh += (s.flags & data::kSampleFromMesh) != 0;
    }
  EXPECT_EQ(mesh, 2u * 24 * 18);  // every grid pixel of both views sees the wall
  const RunResult off = rt.run(graph("test.wall_mesh", {{"use_mesh", false}}));
  ASSERT_TRUE(off.ok()) << error(off, "samples");
  EXPECT_EQ(rt.output(off, "samples", "depth_samples").meta().at("mesh_used"), false);
}

// No points and no mesh: nothing downstream could get depth (a NeRF capture
// ran the photo benchmark for minutes to black frames), so it is refused.
TEST_F(SamplesNode, EmptyPointCloudWithoutMeshIsRefusedByName) {
  const RunResult r = rt.run(graph("test.no_points", json::object()));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(error(r, "samples").find("input 'scene' has no 3D points"), std::string::npos) << error(r, "samples");
}

TEST_F(SamplesNode, SuperpixelsOfAnotherSceneAreRefused) {
  const RunResult r = rt.run(graph("test.wall", json::object(), "test.other"));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(error(r, "samples").find("has 1 views but input 'scene' has 2 cameras"), std::string::npos)
      << error(r, "samples");
}
