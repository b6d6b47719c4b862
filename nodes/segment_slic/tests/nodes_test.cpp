// ibr.segment.slic through the real registry, executor and cache.
#include "ibrflow/segment_slic/nodes.h"

#include "ibrflow/data/superpixels.h"
#include "ibrflow/segment_slic/slic.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/scene_source.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

data::Scene two_views() {
  data::Scene s;
  s.format = "test";
  for (int i = 0; i < 2; ++i) {
    data::Camera c;
    c.name = "view" + std::to_string(i);
    c.width = 96 + 32 * i, c.height = 64;
    c.fx = c.fy = 80, c.cx = c.width / 2.0, c.cy = 32;
    c.t = Eigen::Vector3d(-0.3 * i, 0, 0);
    s.cameras.push_back(c);
  }
  return s;
}

std::vector<cv::Mat> striped(const data::Scene& s) {
  std::vector<cv::Mat> out;
  for (const auto& c : s.cameras) {
    cv::Mat m(c.height, c.width, CV_8UC3);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x)
        m.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(x / 16 * 40), uchar(y / 16 * 60), uchar((x + y) % 7 * 30));
    out.push_back(m);
  }
  return out;
}

class SlicNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_segment_slic_nodes(rt.registry());
    test::register_scene_source(rt.registry(), "test.scene", [] {
      auto s = two_views();
      return std::pair{s, striped(s)};
    });
    test::register_scene_source(rt.registry(), "test.empty_scene", [] {
      data::Scene s;
      s.format = "test";
      return std::pair{s, std::vector<cv::Mat>{}};
    });
  }
  Graph graph(const std::string& scene_type, json params) {
    Graph g;
    g.id = "test";
    g.base_dir = rt.dir();
    g.nodes = {node("scene", scene_type), node("slic", "ibr.segment.slic", std::move(params))};
    g.links = {link("scene.scene -> slic.scene")};
    return g;
  }
  test::Runtime rt;
};

}  // namespace

TEST_F(SlicNode, EveryParamIsDocumented) {
  const NodeType* t = rt.registry().find("ibr.segment.slic");
  ASSERT_NE(t, nullptr);
  EXPECT_FALSE(t->doc.empty());
  for (const auto& p : t->params) {
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Float) {
      EXPECT_TRUE(p.min && p.max) << p.name << " needs a range";
      EXPECT_FALSE(p.unit.empty()) << p.name << " needs a unit";
    }
  }
  // Params named once: the descriptor's defaults are SlicParams{}'s.
  json defaults = t->default_params();
  defaults.erase("max_megapixels");  // a check of the node, not of the algorithm
  EXPECT_EQ(segment_slic::param_table().write(segment_slic::SlicParams{}), defaults);
  json by_size = t->default_params();
  by_size["mode"] = "size";
  EXPECT_FALSE(param_enabled(*t->find_param("count"), by_size));
  EXPECT_TRUE(param_enabled(*t->find_param("region_size"), by_size));
}

TEST_F(SlicNode, MatchesTheAlgorithmPerView) {
  const RunResult r = rt.run(graph("test.scene", {{"count", 24}, {"hist_bins", 8}}));
  ASSERT_TRUE(r.ok()) << (r.find("slic") ? r.find("slic")->error : "");
  const Artifact a = rt.output(r, "slic", "superpixels");
  ASSERT_EQ(data::superpixel_view_count(a), 2);
  const auto scene = two_views();
  const auto images = striped(scene);
  segment_slic::SlicParams p;
  p.count = 24;
  p.hist_bins = 8;
  for (int i = 0; i < 2; ++i) {
    const auto got = data::read_superpixel_view(a, i);
    const auto want = segment_slic::segment(images[static_cast<std::size_t>(i)], p);
    EXPECT_EQ(got.name, "view" + std::to_string(i));
    EXPECT_EQ(cv::norm(got.labels, want.labels, cv::NORM_INF), 0.0);
    ASSERT_EQ(got.superpixels.size(), want.superpixels.size());
    EXPECT_EQ(got.superpixels.back().hist, want.superpixels.back().hist);
    EXPECT_TRUE(a.has_file("000" + std::to_string(i) + ".boundaries.png"));
  }
  EXPECT_EQ(a.meta().at("superpixels_per_view").size(), 2u);
  EXPECT_EQ(a.meta().at("algorithm"), "slico");
  EXPECT_FALSE(rt.progress().empty());
  EXPECT_TRUE(rt.run(graph("test.scene", {{"count", 24}, {"hist_bins", 8}})).find("slic")->cache_hit);
}

TEST_F(SlicNode, SceneWithoutViews) {
  const RunResult r = rt.run(graph("test.empty_scene", json::object()));
  ASSERT_TRUE(r.ok()) << r.find("slic")->error;
  EXPECT_EQ(data::superpixel_view_count(rt.output(r, "slic", "superpixels")), 0);
}

TEST_F(SlicNode, ViewsOverThePixelLimitAreRefusedNamingViewSizeAndParam) {
  const RunResult r = rt.run(graph("test.scene", {{"max_megapixels", 0.007}}));
  ASSERT_FALSE(r.ok());
  const std::string& e = r.find("slic")->error;
  EXPECT_NE(e.find("'view1' is 128x64"), std::string::npos) << e;
  EXPECT_NE(e.find("'max_megapixels'"), std::string::npos) << e;
  EXPECT_TRUE(rt.run(graph("test.scene", {{"max_megapixels", 0.009}})).ok());
}

TEST_F(SlicNode, BadParamIsRefusedBeforeRunning) {
  try {
    const RunResult r = rt.run(graph("test.scene", {{"algorithm", "watershed"}}));
    EXPECT_FALSE(r.ok());
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'algorithm'"), std::string::npos) << e.what();
  }
}
