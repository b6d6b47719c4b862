// ibr.depth.synthesis through the real registry, executor and cache.
#include "ibrflow/depth_synthesis/nodes.h"

#include "ibrflow_test/runtime.h"
#include "ibrflow_test/preprocess_source.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

class SynthesisNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_depth_synthesis_nodes(rt.registry());
    rt.registry().add(test::preprocess_source_node(), "test");
  }

  Graph graph(json src_params = json::object(), json params = json::object()) {
    Graph g;
    g.id = "test";
    g.base_dir = rt.dir();
    g.nodes = {node("src", "test.preprocess_source", std::move(src_params)),
               node("syn", "ibr.depth.synthesis", std::move(params))};
    for (const char* l :
         {"src.scene -> syn.scene", "src.superpixels -> syn.superpixels", "src.depth_samples -> syn.depth_samples"})
      g.links.push_back(link(l));
    return g;
  }

  test::Runtime rt;
};

}  // namespace

TEST_F(SynthesisNode, EveryParamIsDocumented) {
  const NodeType* t = rt.registry().find("ibr.depth.synthesis");
  ASSERT_NE(t, nullptr);
  test::expect_documented(*t);
  // The descriptor's defaults are the algorithm's, by construction (params named once).
  EXPECT_EQ(depth_synthesis::param_table().write(depth_synthesis::SynthesisParams{}), t->default_params());
  const auto p = depth_synthesis::params_from_json(t->default_params());
  const depth_synthesis::SynthesisParams d;
  EXPECT_EQ(p.candidates, d.candidates);
  EXPECT_EQ(p.sources, d.sources);
  EXPECT_EQ(p.min_fraction, d.min_fraction);
  EXPECT_EQ(p.depth_ratio, d.depth_ratio);
  EXPECT_EQ(p.samples_per_target, d.samples_per_target);
}

TEST_F(SynthesisNode, MatchesTheAlgorithmAndCaches) {
  const Graph g = graph({}, {{"samples_per_target", 7}});
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << (r.find("syn") ? r.find("syn")->error : "");
  const Artifact a = rt.output(r, "syn", "depth_samples");
  const auto views = data::read_depth_samples(a);
  ASSERT_EQ(views.size(), 2u);
  depth_synthesis::SynthesisParams p;
  p.samples_per_target = 7;
  for (int i = 0; i < test::kViews; ++i) {
    depth_synthesis::SynthesisStats st;
    const auto expected =
        depth_synthesis::synthesize_depth(test::source_superpixels(i), test::source_samples(i), p, &st);
    const auto& got = views[static_cast<std::size_t>(i)];
    EXPECT_EQ(got.name, expected.name);
    ASSERT_EQ(got.samples.size(), expected.samples.size());
    for (std::size_t k = 0; k < got.samples.size(); ++k) {
      EXPECT_EQ(got.samples[k].xy, expected.samples[k].xy);
      EXPECT_EQ(got.samples[k].depth, expected.samples[k].depth);
      EXPECT_EQ(got.samples[k].flags, expected.samples[k].flags);
    }
    EXPECT_EQ(st.filled, test::kGrid);
  }
  const json& m = a.meta().at("synthesis");
  EXPECT_EQ(m.at("superpixels"), 2 * test::kGrid * test::kRows);
  EXPECT_EQ(m.at("filled"), 2 * test::kGrid);
  EXPECT_EQ(m.at("left"), 0);
  EXPECT_NEAR(m.at("fraction_filled").get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_EQ(a.meta().at("synthesis_per_view").size(), 2u);
  EXPECT_FALSE(rt.progress().empty());
  EXPECT_TRUE(rt.run(g).find("syn")->cache_hit);
}

TEST_F(SynthesisNode, ViewMissingFromTheSceneIsNamed) {
  const RunResult r = rt.run(graph({{"rename", true}}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("syn")->error.find("elsewhere"), std::string::npos) << r.find("syn")->error;
}
