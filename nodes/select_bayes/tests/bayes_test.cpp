// The labelling on constructed textured planes with known answers.
#include "plane_scene.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::select_bayes;
using namespace ibrflow::select_bayes::test;

namespace {

const std::vector<double> kRow{0.0, 0.3, 0.6, 0.9};

void expect_well_formed(const data::SuperpixelLabel& l, const std::string& where) {
  EXPECT_GE(l.label, data::kLabelNone) << where;
  EXPECT_LE(l.label, 2) << where;
  EXPECT_TRUE(std::isfinite(l.probability)) << where;
  EXPECT_GE(l.probability, 0.0) << where;
  EXPECT_LE(l.probability, 1.0 + 1e-12) << where;
  for (double x : l.log_likelihood) EXPECT_TRUE(std::isfinite(x)) << where;  // -inf is stored as kLogZero
}

int scored(const data::LabelView& v) {
  int n = 0;
  for (const auto& l : v.labels) n += l.views > 0;
  return n;
}

}  // namespace

TEST(Bayes, NeighboursAreTheNearestViewsLookingTheSameWay) {
  std::vector<data::Camera> cams;
  const Layout l;
  for (double x : {0.0, 2.0, 0.5, -1.0, 0.2}) cams.push_back(camera_at(static_cast<int>(cams.size()), x, l));
  cams[4].R = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();  // looks back
  EXPECT_EQ(neighbour_views(cams, 0, 2), (std::vector<int>{2, 3}));
  EXPECT_EQ(neighbour_views(cams, 0, 0), (std::vector<int>{2, 3, 1}));
  EXPECT_EQ(neighbour_views(cams, 4, 0), (std::vector<int>{}));
}

// A chunk labels a range of views, scoring them in neighbours it prepared
// and leaving the rest as cameras; its labels are the whole run's.
TEST(Bayes, AViewRangeIsLabelledAsInTheWholeRunAndNeedsItsNeighboursPrepared) {
  const auto in = make_views({0.0, 0.5, 1.0}, slanted(30));
  std::vector<PreparedView> all;
  for (const auto& v : in) all.push_back(prepare_view(v, {}));
  const auto whole = label_views(all, {});
  const auto mid = label_views(all, {}, {}, 1, 2);
  ASSERT_EQ(mid.size(), 1u);
  EXPECT_EQ(mid[0].name, whole[1].name);
  ASSERT_EQ(mid[0].labels.size(), whole[1].labels.size());
  for (std::size_t s = 0; s < mid[0].labels.size(); ++s) {
    EXPECT_EQ(mid[0].labels[s].label, whole[1].labels[s].label) << s;
    EXPECT_EQ(mid[0].labels[s].probability, whole[1].labels[s].probability) << s;
  }
  std::vector<PreparedView> part(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) part[i].source.camera = all[i].camera();
  part[1] = all[1];
  try {
    label_views(part, {}, {}, 1, 2);
    FAIL() << "a view was scored in a neighbour that was not prepared";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("view 1 it is a neighbour of, is not prepared"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(label_views(all, {}, {}, 2, 1), std::invalid_argument);
}

TEST(Bayes, ReferenceDepthAndTheDepthTest) {
  const auto in = make_views({0.0}, slanted(30));
  const PreparedView v = prepare_view(in[0], {});
  const data::Camera& c = v.camera();
  const auto X = hit(c, slanted(30), 40.5, 30.5);
  ASSERT_TRUE(X);
  EXPECT_NEAR(v.reference_depth.at<double>(30, 40), X->z(), 1e-9);  // PLAN depth, not the median
  for (Visibility test : {Visibility::Occlusion, Visibility::SameSurface}) {
    EXPECT_TRUE(visible_in(v, {40.5, 30.5}, X->z() * 1.04, 0.05, test));
    EXPECT_TRUE(visible_in(v, {40.5, 30.5}, X->z() * 0.96, 0.05, test));
    EXPECT_FALSE(visible_in(v, {40.5, 30.5}, X->z() * 1.2, 0.05, test));  // behind the surface: occluded
    EXPECT_FALSE(visible_in(v, {-0.5, 30.5}, X->z(), 0.05, test));        // outside
    EXPECT_FALSE(visible_in(v, {40.5, 30.5}, -1.0, 0.05, test));          // behind the camera
  }
  // In front of the view's own surface: not hidden, but not the same surface either.
  EXPECT_TRUE(visible_in(v, {40.5, 30.5}, X->z() * 0.5, 0.05, Visibility::Occlusion));
  EXPECT_FALSE(visible_in(v, {40.5, 30.5}, X->z() * 0.5, 0.05, Visibility::SameSurface));
  // No reference depth: no evidence of occlusion.
  PreparedView empty = v;
  empty.reference_depth.setTo(0);
  EXPECT_TRUE(visible_in(empty, {40.5, 30.5}, 100.0, 0.05, Visibility::SameSurface));
}

TEST(Bayes, TexturedFrontoParallelWallIsRenderedByAPlane) {
  const auto labels = label(make_views(kRow, wall()));
  ASSERT_EQ(labels.size(), 4u);
  int planar = 0, total = 0;
  for (const auto& v : labels)
    for (const auto& l : v.labels) {
      expect_well_formed(l, v.name);
      if (l.views < 2) continue;
      ++total;
      planar += l.label == 0 || l.label == 1;
      EXPECT_NE(l.label, 2) << v.name;
      // Two planar labels in an exact three-way tie would hold 2/3; the
      // smaller planar sigma2 (the cheap methods win ties) must lift it.
      EXPECT_GT(posterior(l, 0) + posterior(l, 1), 0.7) << v.name;
    }
  EXPECT_GT(total, 100);
  EXPECT_EQ(planar, total);
}

TEST(Bayes, SlantedPlaneWithExactSamplesPrefersPlanOverFplan) {
  const auto labels = label(make_views(kRow, slanted(40)));
  int plan = 0, total = 0;
  for (const auto& v : labels)
    for (const auto& l : v.labels) {
      expect_well_formed(l, v.name);
      if (l.views == 0) continue;
      ++total;
      plan += l.label == 1;
      EXPECT_GT(l.log_likelihood[1], l.log_likelihood[0]) << v.name;
    }
  EXPECT_GT(total, 100);
  EXPECT_GE(plan, total * 9 / 10);
}

TEST(Bayes, WithoutRealSamplesPlanIsImpossibleAndTheProbabilityIsDefined) {
  auto in = make_views(kRow, wall());
  const int s = 20;  // well inside view 0's overlap with its neighbours
  make_synthetic(in[0], s);
  const auto labels = label(in);
  const data::SuperpixelLabel& l = labels[0].labels[s];
  expect_well_formed(l, "synthetic superpixel");
  EXPECT_EQ(l.log_likelihood[1], data::kLogZero);
  EXPECT_TRUE(l.flags & kFlagNoRealSamples);
  EXPECT_EQ(l.real_samples, 0);
  EXPECT_GT(l.views, 0);
  ASSERT_TRUE(l.label == 0 || l.label == 2);
  EXPECT_GT(l.probability, 0.5);
  EXPECT_NEAR(l.probability, posterior(l, l.label), 1e-12);
  EXPECT_NEAR(posterior(l, 0) + posterior(l, 2), 1.0, 1e-12);
}

TEST(Bayes, SuperpixelsOutsideEveryNeighbourFallBackToFplan) {
  // Neighbours at x >= 0.6 see the wall from x = -1.2 on; view 0's first column ends at -1.35.
  const auto labels = label(make_views({0.0, 0.6, 0.9}, wall()));
  const int columns = 96 / 12;
  for (int row = 0; row < 72 / 12; ++row) {
    const data::SuperpixelLabel& l = labels[0].labels[static_cast<std::size_t>(row * columns)];
    EXPECT_EQ(l.views, 0);
    EXPECT_TRUE(l.flags & kFlagFallback);
    EXPECT_EQ(l.label, 0);
    EXPECT_NEAR(l.probability, 1.0 / 3, 1e-12);  // uniform prior over three possible labels
    expect_well_formed(l, "fallback");
  }
  EXPECT_GT(scored(labels[0]), 0);
}

TEST(Bayes, SuperpixelsOccludedInEveryNeighbourFallBack) {
  auto in = make_views(kRow, wall());
  for (std::size_t i = 1; i < in.size(); ++i)  // an occluder at half the depth in every neighbour
    for (auto& p : in[i].planes.planes) p.d *= 0.5, p.median_depth *= 0.5;
  const auto labels = label(in);
  EXPECT_EQ(scored(labels[0]), 0);
  for (const auto& l : labels[0].labels) {
    EXPECT_TRUE(l.flags & kFlagFallback);
    EXPECT_EQ(l.label, 0);
  }
  // View 1 is still scored, but only in view 0: the one neighbour whose depth is right.
  EXPECT_GT(scored(labels[1]), 0);
  for (const auto& l : labels[1].labels) EXPECT_LE(l.views, 1);
}

TEST(Bayes, SameSurfaceTestAlsoRejectsANeighbourWhoseDepthIsTooFar) {
  // Neighbours whose own depth is twice the true one: the one-sided test keeps
  // them (nothing is in front), the two-sided one does not.
  auto in = make_views(kRow, wall());
  for (std::size_t i = 1; i < in.size(); ++i)
    for (auto& p : in[i].planes.planes) p.d *= 2, p.median_depth *= 2;
  BayesParams same;
  same.visibility = Visibility::SameSurface;
  EXPECT_EQ(scored(label(in, same)[0]), 0);
  EXPECT_GT(scored(label(in, {})[0]), 24);
}

TEST(Bayes, SuperpixelWithoutDepthGetsNoLabel) {
  auto in = make_views(kRow, wall());
  const int s = 20;
  std::erase_if(in[0].samples.samples, [&](const data::DepthSample& d) { return d.superpixel == s; });
  in[0].planes.planes[s] = {};
  const auto labels = label(in);
  const auto& l = labels[0].labels[s];
  EXPECT_EQ(l.label, data::kLabelNone);
  EXPECT_EQ(l.probability, 0.0);
  EXPECT_TRUE(l.flags & kFlagNoDepth);
  for (double x : l.log_likelihood) EXPECT_EQ(x, data::kLogZero);
}

TEST(Bayes, ExtremeSigmasGiveFiniteLogLikelihoodsAndValidLabels) {
  const auto in = make_views({0.0, 0.3, 0.6}, slanted(30));
  for (double geom : {1e-12, 1e12})
    for (double planar : {1e-12, 1e12})
      for (double swarp : {1e-12, 1e12}) {
        BayesParams p;
        p.sigma_geom = geom, p.sigma_photo_planar = planar, p.sigma_photo_swarp = swarp;
        const auto labels = label(in, p);
        int valid = 0;
        for (const auto& v : labels)
          for (const auto& l : v.labels) {
            expect_well_formed(l, v.name);
            valid += l.label >= 0;
          }
        EXPECT_EQ(valid, 3 * 48) << geom << " " << planar << " " << swarp;
      }
}

TEST(Bayes, OneSuperpixelPerImage) {
  Layout l;
  l.cell_w = l.width, l.cell_h = l.height, l.samples_per_axis = 4;
  const auto labels = label(make_views({0.0, 0.3, 0.6}, wall(), l), {});
  for (const auto& v : labels) {
    ASSERT_EQ(v.labels.size(), 1u);
    expect_well_formed(v.labels[0], v.name);
    EXPECT_EQ(v.labels[0].views, 2) << v.name;
    EXPECT_TRUE(v.labels[0].label == 0 || v.labels[0].label == 1) << v.name;
  }
}

TEST(Bayes, FiftyThousandSuperpixelsRun) {
  Layout l;
  l.width = 400, l.height = 250, l.cell_w = 2, l.cell_h = 1, l.samples_per_axis = 1;
  l.f = 300;
  BayesParams p;
  p.warp.grid = 2;
  const auto labels = label(make_views({0.0, 0.05, 0.1}, slanted(20), l), p);
  ASSERT_EQ(labels.size(), 3u);
  long long planar = 0, n = 0;
  for (const auto& v : labels) {
    ASSERT_EQ(v.labels.size(), 50000u);
    for (const auto& x : v.labels) {
      ASSERT_GE(x.label, 0);
      ASSERT_TRUE(std::isfinite(x.probability));
      if (x.views == 0) continue;
      ++n;
      planar += x.label != 2;
    }
  }
  EXPECT_GT(n, 100000);
  EXPECT_GT(planar, n * 8 / 10);
}

TEST(Bayes, BetaPriorChangesOnlyPlanByThePriorTerm) {
  const auto in = make_views({0.0, 0.3, 0.6}, slanted(30));
  BayesParams uniform, beta;
  beta.prior = Prior::Beta;
  beta.beta = {3.0, 1.5, 1.0, 8.0};
  const auto a = label(in, uniform), b = label(in, beta);
  const data::Camera& c = in[0].camera;
  int checked = 0;
  for (std::size_t s = 0; s < a[0].labels.size(); ++s) {
    const auto& la = a[0].labels[s];
    const auto& lb = b[0].labels[s];
    EXPECT_EQ(la.log_likelihood[0], lb.log_likelihood[0]);
    EXPECT_EQ(la.log_likelihood[2], lb.log_likelihood[2]);
    std::vector<Eigen::Vector3d> pts;
    for (const auto& d : in[0].samples.samples)
      if (d.superpixel == static_cast<int>(s))
        pts.push_back(d.depth * Eigen::Vector3d((d.xy.x() - c.cx) / c.fx, (d.xy.y() - c.cy) / c.fy, 1));
    const double prior = log_plan_prior(planarity(pts), beta.beta);
    ASSERT_TRUE(std::isfinite(prior));
    EXPECT_NE(prior, 0.0);
    EXPECT_NEAR(lb.log_likelihood[1] - la.log_likelihood[1], prior, 1e-9 * (1 + std::abs(la.log_likelihood[1])));
    ++checked;
  }
  EXPECT_EQ(checked, 48);
}

TEST(Bayes, PixelStrideAndPerFrameSolverAgreeOnAnEasyScene) {
  const auto in = make_views({0.0, 0.3, 0.6}, slanted(40));
  BayesParams a, b;
  b.pixel_stride = 3;
  b.solver = warp::Solver::PerFrame;
  const auto la = label(in, a), lb = label(in, b);
  int same = 0, n = 0;
  for (std::size_t v = 0; v < la.size(); ++v)
    for (std::size_t s = 0; s < la[v].labels.size(); ++s) {
      ++n;
      same += la[v].labels[s].label == lb[v].labels[s].label;
    }
  EXPECT_GE(same, n * 9 / 10);
}

TEST(Bayes, BadInputNamesTheView) {
  auto in = make_views({0.0, 0.3}, wall());
  in[1].image = cv::Mat(10, 10, CV_8UC3);
  try {
    prepare_view(in[1], {});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cam1"), std::string::npos) << e.what();
  }
  BayesParams p;
  p.sigma_photo_swarp = 0;
  EXPECT_THROW(check_params(p), std::invalid_argument);
  p = {};
  p.beta.alpha1 = 0.5;
  EXPECT_THROW(check_params(p), std::invalid_argument);
}
