// Degenerate worlds through the real preprocessing, labelling, rendering and
// evaluation nodes: each either produces finite output or fails with a
// message naming what is wrong; none crashes, hangs or writes NaN.
#include "chain.h"

#include <gtest/gtest.h>

#include <set>

using namespace ibrflow;
using namespace ibrflow::extremes;

namespace {

WorldSpec base() { return {}; }
WorldSpec empty_points() {
  WorldSpec w;
  w.points = Points::None;
  return w;
}
WorldSpec one_spot() {
  WorldSpec w;
  w.points = Points::OneSpot;
  return w;
}
WorldSpec tiny() {
  WorldSpec w;
  w.width = w.height = 1;
  w.focal = 1;
  return w;
}
WorldSpec coincident() {
  WorldSpec w;
  w.centres = {{0, 0, 0}, {1e-9, 0, 0}, {0.5, 0, 0}};
  return w;
}
WorldSpec behind() {
  WorldSpec w;
  w.novel = {{0.4, 0, 10}};  // beyond the wall, looking further away
  return w;
}
WorldSpec facing_away() {
  WorldSpec w;
  w.novel = {{0.4, 0, -1}};
  w.novel_faces_away = true;
  return w;
}
WorldSpec grazing() {
  WorldSpec w;
  w.planes = {wall(6), wall(3, 89)};
  return w;
}
WorldSpec duplicated() {
  WorldSpec w;
  w.centres = {{0, 0, 0}, {0.3, 0, 0}, {0.3, 0, 0}, {0.6, 0, 0}};
  return w;
}
WorldSpec flat() {
  WorldSpec w;
  w.flat = true;
  return w;
}

class Extremes : public ::testing::Test {
 protected:
  void SetUp() override {
    register_chain(rt.registry());
    rt.registry().add(world_node({{"base", base},
                                  {"empty_points", empty_points},
                                  {"one_spot", one_spot},
                                  {"tiny", tiny},
                                  {"coincident", coincident},
                                  {"behind", behind},
                                  {"facing_away", facing_away},
                                  {"grazing", grazing},
                                  {"duplicated", duplicated},
                                  {"flat", flat}}),
                      "test");
  }
  // Runs the chain on a world; every node must succeed with finite output.
  RunResult run_ok(const std::string& world) {
    RunResult r = rt.run(world_graph(rt, world));
    EXPECT_TRUE(r.ok()) << world << ":\n" << failures(r);
    coverage = expect_finite_chain(rt, r);
    return r;
  }
  double metric(const RunResult& r, const std::string& m, const std::string& name) {
    return data::read_metrics(rt.output(r, "metrics_" + m, "metrics")).get(name).value_or(-1);
  }
  test::Runtime rt;
  std::map<std::string, double> coverage;
};

// The control: on the plain world every method covers the frame and matches
// the true image, so the degenerate cases below are measured against a chain
// that works.
TEST_F(Extremes, PlainWorldRendersCloseToTheTruth) {
  const RunResult r = run_ok("base");
  EXPECT_GT(expect_finite_samples(rt.output(r, "samples", "depth_samples")), 100u);
  EXPECT_GT(expect_finite_planes(rt.output(r, "planes", "planes")), 40);
  EXPECT_GT(expect_finite_labels(rt.output(r, "bayes", "labels")), 100);
  for (const std::string& m : kRenderers) {
    EXPECT_GT(coverage.at(m), 0.9) << m;
    EXPECT_GT(metric(r, m, "psnr"), 18) << m;
  }
}

// No points and no mesh: nothing downstream could have depth, so the samples
// node refuses the scene by name instead of rendering black frames.
TEST_F(Extremes, EmptyPointCloudIsRefusedBeforeAnythingIsRendered) {
  const RunResult r = rt.run(world_graph(rt, "empty_points"));
  ASSERT_FALSE(r.ok());
  const NodeStats* s = r.find("samples");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state, NodeState::Failed);
  EXPECT_NE(s->error.find("no 3D points"), std::string::npos) << s->error;
  for (const std::string& m : kRenderers) {
    const NodeStats* n = r.find(m);
    ASSERT_NE(n, nullptr) << m;
    EXPECT_EQ(n->state, NodeState::Skipped) << m;
  }
}

TEST_F(Extremes, AllPointsInOneSuperpixel) {
  const RunResult r = run_ok("one_spot");
  const auto real = data::read_depth_samples(rt.output(r, "samples", "depth_samples"));
  std::set<int> ids;
  for (const auto& s : real.at(0).samples) ids.insert(s.superpixel);
  ASSERT_EQ(ids.size(), 1u) << "the world should put view 0's points in one superpixel";
  // Synthesis spreads that one superpixel's depth to similar ones.
  EXPECT_GT(expect_finite_samples(rt.output(r, "syn", "depth_samples")),
            expect_finite_samples(rt.output(r, "samples", "depth_samples")));
}

TEST_F(Extremes, OnePixelImages) {
  run_ok("tiny");
  EXPECT_EQ(coverage.size(), kRenderers.size());
}

TEST_F(Extremes, CamerasANanometreApart) {
  const RunResult r = run_ok("coincident");
  EXPECT_GT(expect_finite_labels(rt.output(r, "bayes", "labels")), 0);
  for (const std::string& m : kRenderers) EXPECT_GT(coverage.at(m), 0.9) << m;
}

TEST_F(Extremes, NovelCameraBehindEverythingCoversNothing) {
  for (const char* world : {"behind", "facing_away"}) {
    const RunResult r = run_ok(world);
    for (const std::string& m : kRenderers) EXPECT_LT(coverage.at(m), 0.01) << world << " " << m;
  }
}

// A wall at 89 deg to the rays: its planes are fitted but refused as grazing
// (max_grazing_deg 80), never kept as valid.
TEST_F(Extremes, GrazingPlaneIsNotKeptAsValid) {
  const RunResult r = run_ok("grazing");
  const Artifact& sp = rt.output(r, "slic", "superpixels");
  const auto planes = data::read_planes(rt.output(r, "planes", "planes"));
  const data::Scene scene = data::read_scene(rt.output(r, "src", "scene"));
  int refused = 0;
  for (std::size_t v = 0; v < planes.size(); ++v) {
    const auto view = data::read_superpixel_view(sp, static_cast<int>(v));
    const auto& cam = scene.cameras[v];
    for (std::size_t k = 0; k < planes[v].planes.size(); ++k) {
      const auto& p = planes[v].planes[k];
      const Eigen::Vector2d c = view.superpixels[k].centroid;
      const Eigen::Vector3d ray((c.x() - cam.cx) / cam.fx, (c.y() - cam.cy) / cam.fy, 1);
      const double deg = std::acos(std::abs(p.n.dot(ray.normalized()))) * 180 / std::numbers::pi;
      if (p.flags & data::kPlaneValid) {
        EXPECT_LE(deg, 80.0 + 1e-9) << planes[v].name << " superpixel " << k;
      } else if (p.flags & data::kFrontoValid) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0);
  for (const std::string& m : kRenderers) EXPECT_GT(coverage.at(m), 0.5) << m;
}

TEST_F(Extremes, DuplicatedViewRendersLikeTheOthers) {
  const RunResult r = run_ok("duplicated");
  const auto labels = data::read_labels(rt.output(r, "bayes", "labels"));
  ASSERT_EQ(labels.size(), 4u);
  EXPECT_EQ(labels[1].labels.size(), labels[2].labels.size());
  for (const std::string& m : kRenderers) {
    EXPECT_GT(coverage.at(m), 0.9) << m;
    EXPECT_GT(metric(r, m, "psnr"), 18) << m;
  }
}

// Flat colour: SLIC on zero gradients, chi2 of identical histograms in
// synthesis, photo-consistency MSE 0 in the labels, SSIM of flat images.
TEST_F(Extremes, FlatColourImagesStayFinite) {
  const RunResult r = run_ok("flat");
  EXPECT_GT(expect_finite_labels(rt.output(r, "bayes", "labels")), 0);
  for (const std::string& m : kRenderers) {
    EXPECT_GT(coverage.at(m), 0.9) << m;
    EXPECT_GT(metric(r, m, "ssim"), 0.9) << m;
    EXPECT_LE(metric(r, m, "ssim"), 1.0 + 1e-9) << m;
  }
}

}  // namespace
