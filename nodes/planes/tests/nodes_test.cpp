// ibr.geometry.planes through the real registry, executor and cache, fed
// directly and through depth synthesis.
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/planes/nodes.h"

#include "ibrflow_test/runtime.h"
#include "ibrflow_test/preprocess_source.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

class PlanesNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_depth_synthesis_nodes(rt.registry());
    register_planes_nodes(rt.registry());
    rt.registry().add(test::preprocess_source_node(), "test");
  }

  // src -> [syn ->] planes
  Graph graph(bool synthesis) {
    Graph g;
    g.id = "test";
    g.base_dir = rt.dir();
    g.nodes = {node("src", "test.preprocess_source"), node("planes", "ibr.geometry.planes")};
    const std::string samples = synthesis ? "syn.depth_samples" : "src.depth_samples";
    if (synthesis) {
      g.nodes.push_back(node("syn", "ibr.depth.synthesis"));
      for (const char* l :
           {"src.scene -> syn.scene", "src.superpixels -> syn.superpixels", "src.depth_samples -> syn.depth_samples"})
        g.links.push_back(link(l));
    }
    g.links.push_back(link("src.scene -> planes.scene"));
    g.links.push_back(link("src.superpixels -> planes.superpixels"));
    g.links.push_back(link(samples + " -> planes.depth_samples"));
    return g;
  }

  test::Runtime rt;
};

constexpr int kTop = test::kGrid * (test::kRows - 1);  // superpixels with real samples

}  // namespace

TEST_F(PlanesNode, EveryParamIsDocumented) {
  const NodeType* t = rt.registry().find("ibr.geometry.planes");
  ASSERT_NE(t, nullptr);
  test::expect_documented(*t);
  // Declared once: the descriptor's defaults are the struct's, and reading
  // them back gives the struct.
  EXPECT_EQ(planes::param_table().write(planes::PlaneParams{}), t->default_params());
  EXPECT_EQ(planes::param_table().write(planes::params_from_json(t->default_params())), t->default_params());
}

TEST_F(PlanesNode, RecoversThePlaneAndLeavesEmptySuperpixelsWithoutOne) {
  const RunResult r = rt.run(graph(false));
  ASSERT_TRUE(r.ok()) << r.find("planes")->error;
  const Artifact a = rt.output(r, "planes", "planes");
  const auto views = data::read_planes(a);
  ASSERT_EQ(views.size(), 2u);
  for (const auto& v : views) {
    ASSERT_EQ(v.planes.size(), static_cast<std::size_t>(test::kGrid * test::kRows));
    for (int i = 0; i < static_cast<int>(v.planes.size()); ++i) {
      const auto& p = v.planes[static_cast<std::size_t>(i)];
      if (i < kTop) {
        ASSERT_TRUE(p.flags & data::kPlaneValid) << v.name << " " << i;
        EXPECT_LT(std::atan2(p.n.cross(test::kPlaneN).norm(), p.n.dot(test::kPlaneN)), 1e-6);
        EXPECT_NEAR(p.d, test::kPlaneD, 1e-6);
        EXPECT_EQ(p.inliers, 12);
      } else {
        EXPECT_EQ(p.flags, data::kPlaneNone) << v.name << " " << i;
      }
    }
  }
  const json& m = a.meta().at("planes");
  EXPECT_EQ(m.at("valid"), 2 * kTop);
  EXPECT_EQ(m.at("none"), 2 * test::kGrid);
  EXPECT_EQ(m.at("rejected").at("no_samples"), 2 * test::kGrid);
  EXPECT_TRUE(rt.run(graph(false)).find("planes")->cache_hit);
}

TEST_F(PlanesNode, SynthesizedSuperpixelsGetFrontoParallelPlanes) {
  const RunResult r = rt.run(graph(true));
  ASSERT_TRUE(r.ok()) << r.find("planes")->error;
  const auto views = data::read_planes(rt.output(r, "planes", "planes"));
  for (const auto& v : views)
    for (int i = kTop; i < static_cast<int>(v.planes.size()); ++i) {
      const auto& p = v.planes[static_cast<std::size_t>(i)];
      EXPECT_TRUE(p.flags & data::kFrontoValid) << i;
      EXPECT_TRUE(p.flags & data::kDepthSynthetic) << i;
      EXPECT_GT(p.median_depth, 0);
      // All synthetic samples share one depth: the plane is fronto-parallel.
      EXPECT_NEAR(std::abs(p.n.z()), 1.0, 1e-9) << i;
      EXPECT_NEAR(p.d, -p.median_depth, 1e-9) << i;
    }
}

TEST_F(PlanesNode, MisnamedViewFails) {
  Graph g = graph(false);
  g.nodes[0].params["rename"] = true;
  const RunResult r = rt.run(g);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("planes")->error.find("elsewhere"), std::string::npos);
}
