// The simulated MVS fails where real MVS fails and its points and tracks
// are what it says they are.
#include "fixture.h"

#include "ibrflow/node.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::scene_synthetic;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

std::vector<ViewRender> train_renders(const Generated& g) {
  std::vector<ViewRender> out;
  for (int i : g.train_views) out.push_back(g.renders[static_cast<std::size_t>(i)]);
  return out;
}

}  // namespace

TEST(Mvs, CoverageIsLowOnPaintAndGlassHighOnFacades) {
  const Generated& g = fixture::small_scene();
  std::printf(
      "[coverage] %dx%d, %zu training views, %.3f candidates per pixel, NCC >= %.2f; "
      "coverage = kept / candidate surface samples (interior: whole 7x7 patch on the material)\n",
      g.train.cameras[0].width, g.train.cameras[0].height, g.train.cameras.size(), fixture::small_mvs().sample_density,
      fixture::small_mvs().ncc_threshold);
  for (int m = 1; m < kMaterialCount; ++m) {
    const MaterialStats& s = g.mvs.stats[static_cast<std::size_t>(m)];
    std::printf("[coverage] %-11s %6zu candidates %6zu kept  coverage %5.1f %%  interior %5.1f %% of %zu\n",
                material_name(m), s.candidates, s.kept, 100 * s.coverage(), 100 * s.interior_coverage(),
                s.interior_candidates);
    ::testing::Test::RecordProperty(std::string("coverage_") + material_name(m), std::to_string(s.coverage()));
  }
  const auto& st = g.mvs.stats;
  for (int m : {kFacade, kCarPaint, kCarWindow}) ASSERT_GT(st[m].candidates, 100u) << material_name(m);
  EXPECT_GT(st[kFacade].coverage(), 0.6);
  EXPECT_LT(st[kCarPaint].coverage(), 0.2);
  EXPECT_LT(st[kCarWindow].coverage(), 0.2);
  // Vegetation is hard too, the textured pillar and ground are not.
  EXPECT_LT(st[kVegetation].coverage(), st[kFacade].coverage());
  EXPECT_GT(st[kPillar].coverage(), 0.5);
  EXPECT_GT(st[kGround].coverage(), 0.5);
}

TEST(Mvs, TracksReprojectWithinTheNoise) {
  const Generated& g = fixture::small_scene();
  const double sigma = fixture::small_mvs().noise;
  ASSERT_FALSE(g.mvs.points.empty());
  double in_err = 0, out_err = 0;
  std::size_t n_in = 0, n_out = 0;
  for (std::size_t i = 0; i < g.mvs.points.size(); ++i) {
    const auto& p = g.mvs.points[i];
    ASSERT_GE(p.track.size(), 2u);
    // The first observation is the reference pixel centre.
    EXPECT_EQ(p.track[0].view, g.mvs.reference[i]);
    EXPECT_EQ(p.track[0].xy.x() - std::floor(p.track[0].xy.x()), 0.5);
    for (const auto& o : p.track) {
      const data::Camera& c = g.train.cameras[static_cast<std::size_t>(o.view)];
      Vector2d q;
      double z = 0;
      ASSERT_TRUE(c.project(p.X, q, &z));
      const double e = (q - o.xy).norm();
      if (g.mvs.outlier[i]) {
        out_err += e, ++n_out;
        continue;
      }
      // |noise| < 6 sigma but with probability ~1e-7 (chi, 3 dof).
      EXPECT_LE(e, c.fx * 6 * sigma / (z - 6 * sigma) + 1e-6) << "point " << i << " view " << o.view;
      in_err += e, ++n_in;
    }
  }
  ASSERT_GT(n_out, 0u);
  std::printf("[tracks] %zu observations of inliers: mean reprojection error %.4f px; outliers %.2f px\n", n_in,
              in_err / static_cast<double>(n_in), out_err / static_cast<double>(n_out));
  EXPECT_GT(out_err / static_cast<double>(n_out), 5 * in_err / static_cast<double>(n_in));
}

TEST(Mvs, WithoutNoiseEveryPointLiesOnTheSurfaceItsTrackSees) {
  const Generated& g = fixture::small_scene();
  MvsParams p = fixture::small_mvs();
  p.noise = 0;
  p.outlier_fraction = 0;
  const auto renders = train_renders(g);
  const MvsResult r = simulate_mvs(g.train.cameras, renders, p);
  ASSERT_GT(r.points.size(), 100u);
  for (const auto& pt : r.points) {
    EXPECT_LT(pt.error, 1e-6);
    for (const auto& o : pt.track) {
      const data::Camera& c = g.train.cameras[static_cast<std::size_t>(o.view)];
      Vector2d q;
      double z = 0;
      ASSERT_TRUE(c.project(pt.X, q, &z));
      EXPECT_LT((q - o.xy).norm(), 1e-6);
      const cv::Mat& d = renders[static_cast<std::size_t>(o.view)].depth;
      // Visible in every track view: GT depth near its projection agrees.
      bool agrees = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = std::clamp(static_cast<int>(q.x()) + dx, 0, d.cols - 1);
          const int y = std::clamp(static_cast<int>(q.y()) + dy, 0, d.rows - 1);
          agrees = agrees || std::abs(d.at<float>(y, x) - z) < 0.011 * z;
        }
      EXPECT_TRUE(agrees) << "view " << o.view;
    }
  }
  // Same inputs, same points.
  const MvsResult again = simulate_mvs(g.train.cameras, renders, p);
  ASSERT_EQ(again.points.size(), r.points.size());
  for (std::size_t i = 0; i < r.points.size(); ++i) EXPECT_EQ(again.points[i].X, r.points[i].X);
}

TEST(Mvs, OutlierFractionAndThresholdDoWhatTheySay) {
  const Generated& g = fixture::small_scene();
  const auto renders = train_renders(g);
  MvsParams p = fixture::small_mvs();
  p.outlier_fraction = 0.25;
  const MvsResult r = simulate_mvs(g.train.cameras, renders, p);
  std::size_t n = 0;
  for (auto o : r.outlier) n += o;
  const double f = static_cast<double>(n) / static_cast<double>(r.points.size());
  EXPECT_NEAR(f, 0.25, 0.03) << n << " of " << r.points.size();
  p.ncc_threshold = 0.95;
  const MvsResult strict = simulate_mvs(g.train.cameras, renders, p);
  EXPECT_LT(strict.points.size(), r.points.size());
}

TEST(Mvs, MoreRequiredViewsThanTrainingViewsIsAClearError) {
  const Generated& g = fixture::small_scene();
  MvsParams p = fixture::small_mvs();
  p.min_views = static_cast<int>(g.train.cameras.size()) + 1;
  try {
    simulate_mvs(g.train.cameras, train_renders(g), p);
    FAIL() << "expected NodeError";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("mvs_min_views"), std::string::npos) << e.what();
  }
}

// Exposure jitter: each training view's image is its render times the
// recorded per-channel factors (to rounding, below saturation); held-out
// views and the geometry are untouched; zero jitter changes nothing.
TEST(ExposureJitter, TrainingImagesAreScaledByTheirRecordedFactorsAndHeldOutOnesKept) {
  const Generated& base = fixture::small_scene();
  Generated g = base;
  for (auto& r : g.renders) r.rgb = r.rgb.clone();
  jitter_exposure(g, ExposureJitter{});
  for (std::size_t i = 0; i < g.renders.size(); ++i)
    EXPECT_EQ(cv::norm(g.renders[i].rgb, base.renders[i].rgb, cv::NORM_INF), 0) << "no jitter, no change";
  jitter_exposure(g, ExposureJitter{0.2, 0.05, 7});
  const json& views = g.train.extra.at("synthetic").at("exposure").at("views");
  ASSERT_EQ(views.size(), g.train_views.size());
  for (std::size_t k = 0; k < g.train_views.size(); ++k) {
    const auto v = static_cast<std::size_t>(g.train_views[k]);
    EXPECT_EQ(views[k].at("name"), g.train.cameras[k].name);
    const double f[3] = {views[k]["rgb"][0].get<double>(), views[k]["rgb"][1].get<double>(),
                         views[k]["rgb"][2].get<double>()};
    for (double x : f) EXPECT_TRUE(x > std::exp(-0.25) && x < std::exp(0.25)) << x;
    long checked = 0;
    for (int y = 0; y < base.renders[v].rgb.rows; y += 7)
      for (int x = 0; x < base.renders[v].rgb.cols; x += 7) {
        const cv::Vec3b a = base.renders[v].rgb.at<cv::Vec3b>(y, x), b = g.renders[v].rgb.at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) {
          const double want = a[c] * f[2 - c];  // BGR in the image, RGB in the record
          if (want < 254) {
            EXPECT_NEAR(b[c], want, 0.51);
            ++checked;
          }
        }
      }
    EXPECT_GT(checked, 100);
  }
  for (int h : g.heldout_views)
    EXPECT_EQ(cv::norm(g.renders[static_cast<std::size_t>(h)].rgb, base.renders[static_cast<std::size_t>(h)].rgb,
                       cv::NORM_INF),
              0)
        << "held-out views keep the true colours";
  EXPECT_EQ(g.mvs.points.size(), base.mvs.points.size()) << "the geometry is the same";
}
