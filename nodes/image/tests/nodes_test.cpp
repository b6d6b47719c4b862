// The image nodes run through the real registry, executor and cache.
#include "ibrflow/image/nodes.h"

#include "ibrflow/data/image_set.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/image/pattern.h"
#include "ibrflow/image/quality.h"
#include "ibrflow/validate.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

class ImageNodes : public ::testing::Test {
 protected:
  void SetUp() override { register_image_nodes(rt.registry()); }

  Graph graph(std::vector<GraphNode> nodes, std::vector<std::string> links) {
    Graph g;
    g.id = "test";
    g.base_dir = rt.dir();
    g.nodes = std::move(nodes);
    for (const auto& l : links) g.links.push_back(link(l));
    return g;
  }

  const NodeStats& expect_ok(const RunResult& r, const std::string& n) {
    const NodeStats* s = r.find(n);
    EXPECT_NE(s, nullptr) << n;
    EXPECT_TRUE(s->state == NodeState::Done || s->state == NodeState::Cached) << n << ": " << s->error;
    return *s;
  }

  test::Runtime rt;
  const json small_pattern = {{"count", 3}, {"width", 64}, {"height", 48}, {"seed", 11}};
};

}  // namespace

TEST_F(ImageNodes, EveryParamIsDocumented) {
  for (const char* id : {"ibr.image.pattern", "ibr.image.blur", "ibr.image.resize", "ibr.eval.image_metrics"}) {
    const NodeType* t = rt.registry().find(id);
    ASSERT_NE(t, nullptr) << id;
    EXPECT_FALSE(t->doc.empty()) << id;
    for (const auto& p : t->params) {
      EXPECT_FALSE(p.doc.empty()) << id << "." << p.name;
      if (p.kind == ParamKind::Int || p.kind == ParamKind::Float) {
        EXPECT_TRUE(p.min && p.max) << id << "." << p.name << " needs a range";
        EXPECT_TRUE(p.name == "seed" || !p.unit.empty()) << id << "." << p.name << " needs a unit";
      }
    }
    for (const auto& p : t->inputs) EXPECT_FALSE(p.doc.empty()) << id << " input " << p.name;
    for (const auto& p : t->outputs) EXPECT_FALSE(p.doc.empty()) << id << " output " << p.name;
  }
}

TEST_F(ImageNodes, DefaultsAreTheOptionsStructs) {
  test::expect_struct_defaults(rt.registry(), "ibr.image.pattern", image::pattern_params());
  test::expect_struct_defaults(rt.registry(), "ibr.image.blur", image::blur_params());
  test::expect_struct_defaults(rt.registry(), "ibr.image.resize", image::resize_params());
  // Each size param is live only in its mode.
  const NodeType* resize = rt.registry().find("ibr.image.resize");
  json by_width = resize->default_params();
  by_width["mode"] = "width";
  EXPECT_TRUE(param_enabled(*resize->find_param("scale"), resize->default_params()));
  EXPECT_FALSE(param_enabled(*resize->find_param("width"), resize->default_params()));
  EXPECT_FALSE(param_enabled(*resize->find_param("scale"), by_width));
  EXPECT_TRUE(param_enabled(*resize->find_param("width"), by_width));
}

TEST_F(ImageNodes, PatternNodeMatchesTheAlgorithm) {
  const Graph g = graph({node("gen", "ibr.image.pattern", small_pattern)}, {});
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Artifact a = rt.output(r, "gen", "images");
  const data::ImageSet s = data::read_image_set(a);
  image::PatternSpec spec;
  spec.count = 3, spec.width = 64, spec.height = 48, spec.seed = 11;
  const auto expected = image::render_pattern(spec);
  ASSERT_EQ(s.images.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(cv::norm(s.images[i], expected[i], cv::NORM_INF), 0.0);
  EXPECT_EQ(a.meta().at("camera_x").size(), 3u);
  EXPECT_FALSE(rt.progress().empty());
  // A second run is a cache hit.
  EXPECT_TRUE(rt.run(g).nodes[0].cache_hit);
}

TEST_F(ImageNodes, BlurZeroThenMetricsIsPerfect) {
  const Graph g =
      graph({node("gen", "ibr.image.pattern", small_pattern), node("same", "ibr.image.blur", {{"sigma", 0}}),
             node("soft", "ibr.image.blur", {{"sigma", 2.5}}), node("m_same", "ibr.eval.image_metrics"),
             node("m_soft", "ibr.eval.image_metrics")},
            {"gen.images -> same.images", "gen.images -> soft.images", "same.images -> m_same.images",
             "gen.images -> m_same.reference", "soft.images -> m_soft.images", "gen.images -> m_soft.reference"});
  const RunResult r = rt.run(g);
  for (const auto& n : r.nodes) expect_ok(r, n.node);
  const data::Metrics same = data::read_metrics(rt.output(r, "m_same", "metrics"));
  EXPECT_EQ(*same.get("psnr_db"), image::kPsnrCapDb);
  EXPECT_EQ(*same.get("capped_count"), 3.0);
  EXPECT_NEAR(*same.get("ssim"), 1.0, 1e-9);
  const data::Metrics soft = data::read_metrics(rt.output(r, "m_soft", "metrics"));
  EXPECT_LT(*soft.get("psnr_db"), 40.0);
  EXPECT_GT(*soft.get("psnr_db"), 10.0);
  EXPECT_LT(*soft.get("ssim"), 0.95);
  const auto* t = soft.find_table("per_image");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->rows.size(), 3u);
  EXPECT_EQ(t->rows[0][0], "0000");
}

TEST_F(ImageNodes, ResizeByWidthAndScale) {
  const Graph g = graph({node("gen", "ibr.image.pattern", small_pattern),
                         node("w", "ibr.image.resize", {{"mode", "width"}, {"width", 32}}),
                         node("s", "ibr.image.resize", {{"scale", 1.5}})},
                        {"gen.images -> w.images", "gen.images -> s.images"});
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok());
  const auto w = data::read_image_set_info(rt.output(r, "w", "images"));
  EXPECT_EQ(w.width, 32);
  EXPECT_EQ(w.height, 24);
  EXPECT_EQ(w.names, (std::vector<std::string>{"0000", "0001", "0002"}));
  const auto s = data::read_image_set_info(rt.output(r, "s", "images"));
  EXPECT_EQ(s.width, 96);
  EXPECT_EQ(s.height, 72);
}

TEST_F(ImageNodes, MetricsNamesBothInputsOnSizeMismatch) {
  const Graph g = graph({node("gen", "ibr.image.pattern", small_pattern),
                         node("half", "ibr.image.resize", {{"scale", 0.5}}), node("m", "ibr.eval.image_metrics")},
                        {"gen.images -> half.images", "half.images -> m.images", "gen.images -> m.reference"});
  const RunResult r = rt.run(g);
  EXPECT_FALSE(r.ok());
  const NodeStats* m = r.find("m");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->state, NodeState::Failed);
  EXPECT_NE(m->error.find("input 'images' (3 images of 32x24"), std::string::npos) << m->error;
  EXPECT_NE(m->error.find("input 'reference' (3 images of 64x48"), std::string::npos) << m->error;
  EXPECT_NE(m->error.find("image size"), std::string::npos) << m->error;
}

TEST_F(ImageNodes, MetricsNamesBothInputsOnCountMismatch) {
  json two = small_pattern;
  two["count"] = 2;
  const Graph g = graph({node("a", "ibr.image.pattern", small_pattern), node("b", "ibr.image.pattern", two),
                         node("m", "ibr.eval.image_metrics")},
                        {"a.images -> m.images", "b.images -> m.reference"});
  const RunResult r = rt.run(g);
  const NodeStats* m = r.find("m");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->state, NodeState::Failed);
  EXPECT_NE(m->error.find("'images' (3 images"), std::string::npos) << m->error;
  EXPECT_NE(m->error.find("'reference' (2 images"), std::string::npos) << m->error;
}

TEST_F(ImageNodes, PatternOverBudgetFailsWithAClearError) {
  const Graph g = graph({node("gen", "ibr.image.pattern", {{"count", 100}, {"width", 4096}, {"height", 4096}})}, {});
  const RunResult r = rt.run(g);
  ASSERT_EQ(r.nodes.size(), 1u);
  EXPECT_EQ(r.nodes[0].state, NodeState::Failed);
  EXPECT_NE(r.nodes[0].error.find("more than the limit of 256 MPixel"), std::string::npos) << r.nodes[0].error;
}

TEST_F(ImageNodes, ResizeOverBudgetFails) {
  // 4 x 1024x768 in; 16x makes 4 x 16384x12288, over the budget.
  const Graph g = graph({node("gen", "ibr.image.pattern", {{"count", 4}, {"width", 1024}, {"height", 768}}),
                         node("big", "ibr.image.resize", {{"scale", 16}})},
                        {"gen.images -> big.images"});
  const RunResult r = rt.run(g);
  const NodeStats* s = r.find("big");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state, NodeState::Failed);
  EXPECT_NE(s->error.find("16384x12288"), std::string::npos) << s->error;
}

TEST_F(ImageNodes, OutOfRangeParamsAreRejectedBeforeRunning) {
  Graph g = graph({node("gen", "ibr.image.pattern", {{"count", 0}})}, {});
  const Validation v = validate_graph(g, rt.registry());
  EXPECT_FALSE(v.ok());
  EXPECT_NE(v.summary().find("count"), std::string::npos) << v.summary();
  Graph e = graph({node("r", "ibr.image.resize", {{"mode", "height"}}), node("gen", "ibr.image.pattern")},
                  {"gen.images -> r.images"});
  EXPECT_FALSE(validate_graph(e, rt.registry()).ok());
}
