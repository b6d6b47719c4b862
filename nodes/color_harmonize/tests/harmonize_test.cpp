// Colour harmonization: per-view gains that differ are recovered (within
// 2 %) on a synthetic street with jittered exposure and on a constructed
// scene; consistent images are left as they are; a view with no points or
// a degenerate fit keeps its colours and says so; bad input is refused.
#include "ibrflow/color_harmonize/nodes.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

using namespace ibrflow;
using namespace ibrflow::color_harmonize;
using test::link;
using test::node;

namespace {

// Three views of one smooth texture, each times its own (R, G, B) gains;
// 300 points seen at the same pixel in views 0-2; view 3 sees none.
struct Constructed {
  data::Scene scene;
  std::vector<cv::Mat> images;
  std::vector<std::array<double, 3>> gains = {{1.0, 1.0, 1.0}, {0.8, 0.85, 0.9}, {1.2, 1.1, 1.15}, {0.9, 0.9, 0.9}};
  Constructed() {
    cv::Mat base(96, 128, CV_8UC3);
    cv::RNG rng(3);
    rng.fill(base, cv::RNG::UNIFORM, 30, 200);
    cv::GaussianBlur(base, base, {0, 0}, 4);
    cv::normalize(base, base, 30, 200, cv::NORM_MINMAX);
    for (std::size_t v = 0; v < gains.size(); ++v) {
      data::Camera c;
      c.name = "v" + std::to_string(v);
      c.width = 128, c.height = 96;
      scene.cameras.push_back(c);
      cv::Mat f;
      base.convertTo(f, CV_32FC3);
      f = f.mul(cv::Scalar(gains[v][2], gains[v][1], gains[v][0]));
      cv::Mat img;
      f.convertTo(img, CV_8UC3);
      images.push_back(img);
    }
    for (int k = 0; k < 300; ++k) {
      data::ScenePoint p;
      const Eigen::Vector2d xy(rng.uniform(4.0, 124.0), rng.uniform(4.0, 92.0));
      for (int v = 0; v < 3; ++v) p.track.push_back({v, xy});
      scene.points.push_back(p);
    }
  }
};

}  // namespace

TEST(Harmonize, KnownGainsAreRecoveredAndAViewWithoutPointsKeepsItsColours) {
  const Constructed c;
  const HarmonizeResult r = harmonize(c.scene, c.images, HarmonizeOptions{});
  ASSERT_EQ(r.maps.size(), 4U);
  // The median space is view 0's (gain 1 is the median of 0.8..1.2 per channel).
  for (int v = 0; v < 3; ++v) {
    ASSERT_TRUE(r.maps[static_cast<std::size_t>(v)].fitted) << v;
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(r.maps[static_cast<std::size_t>(v)].rgb[static_cast<std::size_t>(ch)].gain *
                      c.gains[static_cast<std::size_t>(v)][static_cast<std::size_t>(ch)],
                  1.0, 0.02)
          << "view " << v << " channel " << ch;
  }
  EXPECT_FALSE(r.maps[3].fitted);
  EXPECT_NE(r.maps[3].note.find("keeps its colours"), std::string::npos) << r.maps[3].note;
  EXPECT_EQ(cv::norm(apply_map(c.images[3], r.maps[3]), c.images[3], cv::NORM_INF), 0) << "untouched";
  EXPECT_EQ(r.before.per_view[3], -1) << "no pair";
  std::printf("spread %.2f -> %.2f levels (p95 %.1f -> %.1f)\n", r.before.mean, r.after.mean, r.before.p95,
              r.after.p95);
  EXPECT_GT(r.before.mean, 10);
  EXPECT_LT(r.after.mean, 0.1 * r.before.mean);
  HarmonizeOptions affine;
  affine.affine = true;
  const HarmonizeResult a = harmonize(c.scene, c.images, affine);
  EXPECT_NEAR(a.maps[1].rgb[0].gain * 0.8, 1.0, 0.02);
  EXPECT_NEAR(a.maps[1].rgb[0].offset, 0.0, 2.0) << "no offset was applied";
}

// Vignetting no gain can fix: view 1 darkens towards its left edge, view 2
// towards its right. The local correction per 16 px cell removes most of
// what the global maps leave; consistent images stay as they are.
TEST(Harmonize, TheLocalCorrectionFixesWhatOneGainCannot) {
  Constructed c;
  c.scene.cameras.pop_back(), c.images.pop_back();
  cv::RNG rng(9);
  c.scene.points.clear();
  for (int k = 0; k < 3000; ++k) {
    data::ScenePoint p;
    const Eigen::Vector2d xy(rng.uniform(4.0, 124.0), rng.uniform(4.0, 92.0));
    for (int v = 0; v < 3; ++v) p.track.push_back({v, xy});
    c.scene.points.push_back(p);
  }
  for (int v = 1; v < 3; ++v) {
    cv::Mat f;
    c.images[static_cast<std::size_t>(v)].convertTo(f, CV_32FC3);
    for (int y = 0; y < f.rows; ++y)
      for (int x = 0; x < f.cols; ++x) {
        const double t = static_cast<double>(x) / f.cols;
        f.at<cv::Vec3f>(y, x) *= static_cast<float>(v == 1 ? 0.7 + 0.3 * t : 1.0 - 0.3 * t);
      }
    f.convertTo(c.images[static_cast<std::size_t>(v)], CV_8UC3);
  }
  cv::Mat labels(96, 128, CV_32S);
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 128; ++x) labels.at<int>(y, x) = (y / 16) * 8 + x / 16;
  HarmonizeOptions o;
  o.local = true;
  const HarmonizeResult r = harmonize(c.scene, c.images, o);
  std::vector<cv::Mat> global, local;
  int corrected = 0;
  for (std::size_t v = 0; v < 3; ++v) {
    global.push_back(apply_map(c.images[v], r.maps[v]));
    local.push_back(local_refine(global.back(), labels, r.residuals[v], o, &corrected));
    EXPECT_EQ(corrected, 48) << "every cell has points";
  }
  const double before = measure_spread(c.scene, c.images, 1).mean, g = measure_spread(c.scene, global, 1).mean,
               l = measure_spread(c.scene, local, 1).mean;
  std::printf("spread %.2f, global maps %.2f, with the local correction %.2f levels\n", before, g, l);
  EXPECT_NEAR(g, r.after.mean, 0.5) << "measure_spread agrees with harmonize's own";
  EXPECT_LT(l, 0.5 * g);
  // Nothing to correct: the images come back as they were.
  Constructed same;
  for (auto& img : same.images) img = same.images[0].clone();
  const HarmonizeResult s = harmonize(same.scene, same.images, o);
  EXPECT_EQ(cv::norm(local_refine(same.images[1], labels, s.residuals[1], o), same.images[1], cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(local_refine(same.images[1], labels, {}, o), same.images[1], cv::NORM_INF), 0);
  EXPECT_THROW(local_refine(same.images[1], cv::Mat(10, 10, CV_32S, cv::Scalar(0)), {}, o), std::invalid_argument);
}

TEST(Harmonize, ConsistentImagesAreLeftAsTheyAre) {
  Constructed c;
  for (auto& img : c.images) img = c.images[0].clone();
  const HarmonizeResult r = harmonize(c.scene, c.images, HarmonizeOptions{});
  for (int v = 0; v < 3; ++v)
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(r.maps[static_cast<std::size_t>(v)].rgb[static_cast<std::size_t>(ch)].gain, 1.0, 1e-9);
  EXPECT_EQ(r.before.mean, 0);
  EXPECT_EQ(r.after.mean, 0);
  EXPECT_EQ(cv::norm(apply_map(c.images[1], r.maps[1]), c.images[1], cv::NORM_INF), 0);
}

TEST(Harmonize, TurnedOffItChangesNothingAndStillMeasures) {
  const Constructed c;
  HarmonizeOptions off;
  off.enabled = false;
  const HarmonizeResult r = harmonize(c.scene, c.images, off);
  for (const auto& m : r.maps) EXPECT_FALSE(m.fitted);
  EXPECT_GT(r.before.mean, 10);
  EXPECT_EQ(r.after.mean, r.before.mean);
}

TEST(Harmonize, DegenerateFitsAndBadInputAreRefusedByName) {
  Constructed c;
  c.images[1].setTo(0);  // black: no slope to fit
  const HarmonizeResult r = harmonize(c.scene, c.images, HarmonizeOptions{});
  EXPECT_FALSE(r.maps[1].fitted);
  EXPECT_NE(r.maps[1].note.find("degenerate"), std::string::npos) << r.maps[1].note;
  EXPECT_TRUE(r.maps[0].fitted);
  std::vector<cv::Mat> fewer(c.images.begin(), c.images.begin() + 2);
  EXPECT_THROW(harmonize(c.scene, fewer, HarmonizeOptions{}), std::invalid_argument);
  std::vector<cv::Mat> small = c.images;
  small[2] = cv::Mat(10, 10, CV_8UC3);
  try {
    harmonize(c.scene, small, HarmonizeOptions{});
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'v2'"), std::string::npos) << e.what();
  }
  HarmonizeOptions o;
  o.min_points = 1000;
  EXPECT_FALSE(harmonize(c.scene, c.images, o).maps[0].fitted) << "300 points < min_points";
}

namespace {

struct Street {
  test::Runtime rt;
  Street() {
    register_scene_synthetic_nodes(rt.registry());
    register_segment_slic_nodes(rt.registry());
    register_color_harmonize_nodes(rt.registry());
  }
  Graph graph(double gain, double white_balance) {
    Graph g;
    g.id = "harmonize";
    g.base_dir = rt.dir();
    g.nodes = {node("street", "ibr.scene.synthetic",
                    {{"views", 10},
                     {"heldout_every", 5},
                     {"width", 320},
                     {"height", 240},
                     {"exposure_jitter", gain},
                     {"white_balance_jitter", white_balance}}),
               node("harmonize", "ibr.color.harmonize"), node("single", "ibr.color.harmonize", {{"rounds", 1}})};
    g.links = {link("street.scene -> harmonize.scene"), link("street.scene -> single.scene")};
    return g;
  }
};

}  // namespace

// The synthetic street with jittered exposure: the fitted gain times the
// jitter is one constant per channel over the views (the median space's
// level), within 2 %.
TEST(HarmonizeNode, TheStreetsJitteredGainsAreRecoveredWithin2Percent) {
  Street s;
  const RunResult r = s.rt.run(s.graph(0.15, 0.05));
  ASSERT_TRUE(r.ok()) << (r.find("harmonize") ? r.find("harmonize")->error : "");
  const data::Scene in = data::read_scene(s.rt.output(r, "street", "scene"));
  const json& exposure = in.extra.at("synthetic").at("exposure");
  // The largest relative deviation of gain x jitter from its median over the views.
  const auto worst = [&](const std::string& n) {
    const data::Metrics m = data::read_metrics(s.rt.output(r, n, "metrics"));
    const data::MetricsTable* t = m.find_table("views");
    EXPECT_TRUE(t && t->rows.size() == exposure.at("views").size());
    double w = 0;
    for (int ch = 0; ch < 3 && t; ++ch) {
      std::vector<double> k;
      for (std::size_t v = 0; v < t->rows.size(); ++v) {
        EXPECT_TRUE(t->rows[v][2].get<bool>()) << "view " << v << " fitted";
        k.push_back(t->rows[v][static_cast<std::size_t>(3 + ch)].get<double>() *
                    exposure["views"][v]["rgb"][static_cast<std::size_t>(ch)].get<double>());
      }
      std::vector<double> sorted = k;
      std::sort(sorted.begin(), sorted.end());
      for (double x : k) w = std::max(w, std::abs(x / sorted[sorted.size() / 2] - 1));
    }
    return w;
  };
  const double rounds = worst("harmonize"), single = worst("single");
  std::printf("largest gain error: %.4f (3 rounds), %.4f (1 round, the thesis)\n", rounds, single);
  EXPECT_LT(rounds, 0.02);
  EXPECT_LT(rounds, single) << "refitting to harmonized medians makes the views consistent";
  const data::Metrics m = data::read_metrics(s.rt.output(r, "harmonize", "metrics"));
  const double before = *m.get("spread_before"), after = *m.get("spread_after");
  std::printf("street: multi-view colour difference %.2f -> %.2f levels\n", before, after);
  EXPECT_LT(after, before);
  const data::Scene out = data::read_scene(s.rt.output(r, "harmonize", "scene"));
  EXPECT_EQ(out.cameras.size(), in.cameras.size());
  EXPECT_EQ(out.points.size(), in.points.size());
  // The local correction (superpixels of the jittered views): the street's
  // jitter is one gain per view, so it has nothing left to fix and must not
  // make it worse (the vignetting it fixes: TheLocalCorrectionFixesWhatOneGainCannot);
  // without superpixels it is refused by name.
  Graph g = s.graph(0.15, 0.05);
  g.nodes.push_back(node("slic", "ibr.segment.slic", {{"count", 300}}));
  g.nodes.push_back(node("local", "ibr.color.harmonize", {{"local", true}}));
  g.nodes.push_back(node("unlinked", "ibr.color.harmonize", {{"local", true}}));
  for (const char* l : {"street.scene -> slic.scene", "street.scene -> local.scene",
                        "slic.superpixels -> local.superpixels", "street.scene -> unlinked.scene"})
    g.links.push_back(link(l));
  const RunResult lr = s.rt.run(g);
  ASSERT_TRUE(lr.find("local") && lr.find("local")->state == NodeState::Done) << lr.find("local")->error;
  const data::Metrics lm = data::read_metrics(s.rt.output(lr, "local", "metrics"));
  std::printf("street: with the local correction %.2f levels (%g superpixels corrected)\n", *lm.get("spread_after"),
              *lm.get("superpixels_corrected"));
  EXPECT_LT(*lm.get("spread_after"), after + 0.1);
  EXPECT_GT(*lm.get("superpixels_corrected"), 100);
  EXPECT_NE(lr.find("unlinked")->error.find("needs input 'superpixels'"), std::string::npos)
      << lr.find("unlinked")->error;
}

TEST(HarmonizeNode, DefaultsAreTheOptionsStruct) {
  Street s;
  test::expect_struct_defaults(s.rt.registry(), "ibr.color.harmonize", param_table());
}
