// The SWARP system on superpixels with known geometry.
#include "warp_fixture.h"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <stdexcept>

namespace ibrflow::warp {
struct SwarpAccess {
  static const Eigen::MatrixXd& normal(const SwarpSystem& s) { return s.normal_; }
  static bool plausible(const SwarpSystem& s, const Eigen::VectorXd& x, const data::Camera& src,
                        const data::Camera& dst) {
    return s.plausible(x, relative_pose(src, dst), src, dst);
  }
};
}  // namespace ibrflow::warp

using namespace warp_test;

namespace {

const cv::Rect kBox(60, 40, 20, 16);

struct Solved {
  bool ok = false;
  std::vector<Eigen::Vector2d> warped;
  double depth = 0;
};

Solved solve(const SwarpSystem& s, const data::Camera& src, const data::Camera& dst) {
  Solved r;
  r.ok = s.solve(src, dst, r.warped, r.depth);
  return r;
}

// Largest error of the warped mesh (barycentric interpolation) at the
// samples against their true positions in the target.
double max_sample_error(const SuperpixelGeometry& g, const data::Camera& src, const data::Camera& dst,
                        const TruePlane& plane, const WarpOptions& o) {
  const SourceView view = one_superpixel_view(src, g);
  const SwarpSystem sys(g, src, o, Solver::Prefactored);
  const SuperpixelMap m = map_superpixel(view, 0, Method::SWARP, dst, &sys);
  EXPECT_TRUE(m.valid());
  double worst = 0;
  for (const auto& s : g.samples) {
    const auto q = m.map(s.xy);
    if (!q) return 1e300;
    worst = std::max(worst, (q->head<2>() - true_map(src, dst, plane, s.xy).head<2>()).norm());
  }
  return worst;
}

bool all_finite(const Solved& s) {
  for (const auto& v : s.warped)
    if (!v.allFinite()) return false;
  return std::isfinite(s.depth);
}

}  // namespace

TEST(Swarp, RestGridSpansTheGrownBox) {
  const data::Camera src = source_camera();
  WarpOptions o;
  o.grid = 3;
  o.expand_px = 2;
  const SwarpSystem s(plane_superpixel(src, kBox, plane_through(src, {70, 48}, 4, 0), 4), src, o, Solver::Prefactored);
  ASSERT_EQ(s.rest().size(), 9u);
  EXPECT_EQ(s.rest().front(), Eigen::Vector2d(58, 38));
  EXPECT_EQ(s.rest().back(), Eigen::Vector2d(82, 58));  // x + w + 2, y + h + 2
  EXPECT_EQ(s.rest()[1], Eigen::Vector2d(70, 38));      // row-major
  EXPECT_EQ(s.rest()[3], Eigen::Vector2d(58, 48));
  EXPECT_EQ(s.constraints(), 16);
}

TEST(Swarp, FrontoParallelPlaneIsReproduced) {
  const data::Camera src = source_camera();
  const TruePlane plane = plane_through(src, {70, 48}, 4, 0);
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  // A moving target maps the plane by a similarity: nothing to trade off
  // (but the tiny Tikhonov pull toward a pure shift).
  EXPECT_LT(max_sample_error(g, src, translated_target(src), plane, {}), 1e-4);
  // A turning one adds perspective, which the shape term resists (~0.1 px
  // at lambda_s = 1); with a light shape term the samples win.
  WarpOptions light;
  light.shape_weight = 0.01;
  EXPECT_LT(max_sample_error(g, src, target_camera(src), plane, light), 0.05);
}

TEST(Swarp, ModestTiltIsReproduced) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 15, {1, 1, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  WarpOptions light;
  light.shape_weight = 0.01;
  const double err = max_sample_error(g, src, dst, plane, light);
  EXPECT_LT(err, 0.05);
  // The default shape weight keeps the mesh closer to a similarity instead.
  const double stiff = max_sample_error(g, src, dst, plane, {});
  EXPECT_GT(stiff, 2 * err);
  EXPECT_LT(stiff, 0.5);
}

TEST(Swarp, IdentityTargetLeavesTheRestGrid) {
  const data::Camera src = source_camera();
  const TruePlane plane = plane_through(src, {70, 48}, 4, 30);
  for (Solver solver : {Solver::PerFrame, Solver::Prefactored}) {
    const SwarpSystem s(plane_superpixel(src, kBox, plane, 4), src, {}, solver);
    const Solved r = solve(s, src, src);
    ASSERT_TRUE(r.ok);
    for (std::size_t k = 0; k < r.warped.size(); ++k) EXPECT_NEAR((r.warped[k] - s.rest()[k]).norm(), 0, 1e-9);
  }
}

TEST(Swarp, PerFrameAndPrefactoredAgree) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 40, {1, 2, 0});
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  g.samples[3].depth *= 1.3;  // an outlier, so the fit is not exact
  g.samples[7].flags = data::kSampleSynthetic;
  const Solved a = solve(SwarpSystem(g, src, {}, Solver::PerFrame), src, dst);
  const Solved b = solve(SwarpSystem(g, src, {}, Solver::Prefactored), src, dst);
  ASSERT_TRUE(a.ok && b.ok);
  for (std::size_t k = 0; k < a.warped.size(); ++k) EXPECT_NEAR((a.warped[k] - b.warped[k]).norm(), 0, 1e-9);
  EXPECT_EQ(a.depth, b.depth);
}

// per_frame re-factors the normal matrix every solve (as the paper);
// prefactored factors it once when the system is built.
TEST(Swarp, PerFrameFactorsEverySolvePrefactoredOnce) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane_through(src, {70, 48}, 4, 40, {1, 2, 0}), 5);
  const long f0 = swarp_factorizations();
  const SwarpSystem pre(g, src, {}, Solver::Prefactored);
  EXPECT_EQ(swarp_factorizations() - f0, 1);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(solve(pre, src, dst).ok);
  EXPECT_EQ(swarp_factorizations() - f0, 1);
  const long f1 = swarp_factorizations();
  const SwarpSystem per(g, src, {}, Solver::PerFrame);
  EXPECT_EQ(swarp_factorizations() - f1, 0);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(solve(per, src, dst).ok);
  EXPECT_EQ(swarp_factorizations() - f1, 5);
}

TEST(Swarp, SamplesBehindTheTargetDropOutOrFailTheSolve) {
  // A steep plane from depth ~2 to ~6 across the box; the target sits in the
  // source frame at depth `z`, looking the same way, so nearer samples are
  // behind it.
  const data::Camera src = camera("src", Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const TruePlane plane = plane_through(src, {70, 48}, 4, 80);
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 6);
  std::vector<double> z;
  for (const auto& s : g.samples) z.push_back(s.depth);
  std::sort(z.begin(), z.end());
  auto at_depth = [&](double zc) { return camera("dst", Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -zc)); };
  const std::size_t q = z.size() / 4;
  const data::Camera few_behind = at_depth(0.5 * (z[q] + z[q + 1]));
  const Solved a = solve(SwarpSystem(g, src, {}, Solver::PerFrame), src, few_behind);
  const Solved b = solve(SwarpSystem(g, src, {}, Solver::Prefactored), src, few_behind);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_TRUE(all_finite(a));
  for (std::size_t k = 0; k < a.warped.size(); ++k)
    EXPECT_NEAR((a.warped[k] - b.warped[k]).norm(), 0, 1e-9 * std::max(1.0, a.warped[k].norm()));
  EXPECT_GT(a.depth, 0);

  const data::Camera most_behind = at_depth(z[3 * z.size() / 4]);
  for (Solver solver : {Solver::PerFrame, Solver::Prefactored})
    EXPECT_FALSE(solve(SwarpSystem(g, src, {}, solver), src, most_behind).ok);
}

TEST(Swarp, TargetBehindTheSuperpixelFails) {
  const data::Camera src = source_camera();
  const TruePlane plane = plane_through(src, {70, 48}, 4, 0);
  // Turned around, 10 units beyond the plane: everything is behind it.
  const data::Camera dst =
      camera("dst", rotation({0, 1, 0}, 180) * src.R, rotation({0, 1, 0}, 180) * src.t + Eigen::Vector3d(0, 0, -10));
  const SwarpSystem s(plane_superpixel(src, kBox, plane, 4), src, {}, Solver::Prefactored);
  std::vector<Eigen::Vector2d> warped;
  double depth = -1;
  EXPECT_FALSE(s.solve(src, dst, warped, depth));
  EXPECT_FALSE(std::isnan(depth));
}

TEST(Swarp, FewSamplesGiveDefiniteFiniteWarps) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 20);
  const SuperpixelGeometry full = plane_superpixel(src, kBox, plane, 4);

  SuperpixelGeometry none = full;
  none.samples.clear();
  const SwarpSystem empty(none, src, {}, Solver::Prefactored);
  EXPECT_FALSE(empty.valid());
  EXPECT_FALSE(solve(empty, src, dst).ok);

  // One sample: a pure translation that puts it exactly where it belongs.
  SuperpixelGeometry one = full;
  one.samples.resize(1);
  const SwarpSystem s1(one, src, {}, Solver::Prefactored);
  const Eigen::MatrixXd& M = SwarpAccess::normal(s1);
  EXPECT_NEAR((M - M.transpose()).norm(), 0, 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0);
  const Solved r1 = solve(s1, src, dst);
  ASSERT_TRUE(r1.ok);
  const Eigen::Vector2d shift = true_map(src, dst, plane, one.samples[0].xy).head<2>() - one.samples[0].xy;
  for (std::size_t k = 0; k < r1.warped.size(); ++k)
    // The free rotation and scale are held by the 1e-6 pull alone, which
    // costs some digits.
    EXPECT_NEAR((r1.warped[k] - s1.rest()[k] - shift).norm(), 0, 1e-6);

  // Two samples at one place, collinear ones, and three.
  SuperpixelGeometry two = full, line = full, three = full;
  two.samples = {full.samples[0], full.samples[0]};
  line.samples.clear();
  for (int k = 0; k < 4; ++k) {
    data::DepthSample d;
    d.xy = {62.0 + 4 * k, 45};
    d.depth = plane_depth(src, plane, d.xy);
    line.samples.push_back(d);
  }
  three.samples = {full.samples[0], full.samples[5], full.samples[10]};
  for (const SuperpixelGeometry* g : {&two, &line, &three})
    for (Solver solver : {Solver::PerFrame, Solver::Prefactored}) {
      const Solved r = solve(SwarpSystem(*g, src, {}, solver), src, dst);
      ASSERT_TRUE(r.ok);
      EXPECT_TRUE(all_finite(r));
    }
}

TEST(Swarp, UnusableSamplesAreIgnoredAndSyntheticOnesWeighted) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 0);
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 3);
  g.samples[0].depth = std::nan("");
  g.samples[1].depth = -1;
  g.samples[2].weight = 0;
  g.samples[3].xy.x() = std::numeric_limits<double>::infinity();
  g.samples[4].flags = data::kSampleSynthetic;
  WarpOptions o;
  EXPECT_EQ(SwarpSystem(g, src, o, Solver::Prefactored).constraints(), 5);
  o.synthetic_weight = 0;
  EXPECT_EQ(SwarpSystem(g, src, o, Solver::Prefactored).constraints(), 4);
  EXPECT_TRUE(solve(SwarpSystem(g, src, o, Solver::PerFrame), src, dst).ok);
}

TEST(Swarp, HugeShapeWeightKeepsTheRestShape) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3, 60, {1, 0, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  WarpOptions o;
  o.shape_weight = 1e7;
  const SwarpSystem s(g, src, o, Solver::Prefactored);
  const Solved stiff = solve(s, src, dst);
  ASSERT_TRUE(stiff.ok);
  // A similarity scales every vertex pair's distance by one factor and turns
  // it by one angle: the spread of both is its defect.
  const auto defect = [&](const std::vector<Eigen::Vector2d>& w) {
    const auto& q = s.rest();
    const Eigen::Vector2d e0 = w[1] - w[0], f0 = q[1] - q[0];
    const double scale = e0.norm() / f0.norm();
    const double angle = std::atan2(e0.y(), e0.x()) - std::atan2(f0.y(), f0.x());
    double worst = 0;
    for (std::size_t a = 0; a < q.size(); ++a)
      for (std::size_t b = a + 1; b < q.size(); ++b) {
        const Eigen::Vector2d e = w[b] - w[a], f = q[b] - q[a];
        worst = std::max(worst, std::abs(e.norm() / f.norm() / scale - 1));
        worst = std::max(worst, std::abs(std::remainder(std::atan2(e.y(), e.x()) - std::atan2(f.y(), f.x()) - angle,
                                                        2 * std::numbers::pi)));
      }
    return worst;
  };
  EXPECT_LT(defect(stiff.warped), 1e-5);
  // The plane's foreshortening is no similarity: a light shape term follows
  // it (so the check above would catch a shape term that does nothing).
  o.shape_weight = 0.01;
  const Solved loose = solve(SwarpSystem(g, src, o, Solver::Prefactored), src, dst);
  ASSERT_TRUE(loose.ok);
  EXPECT_GT(defect(loose.warped), 1e-2);
}

TEST(Swarp, NoShapeWeightWithEnoughSamplesStaysFinite) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 30);
  for (double ls : {0.0, 1e-12}) {
    WarpOptions o;
    o.shape_weight = ls;
    const double err = max_sample_error(plane_superpixel(src, kBox, plane, 6), src, dst, plane, o);
    EXPECT_LT(err, 0.05) << "lambda_s " << ls;
  }
}

TEST(Swarp, OnePixelAndImageSizedSuperpixels) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane fronto = plane_through(src, {80, 60}, 4, 0);
  WarpOptions o;
  o.expand_px = 0;
  SuperpixelGeometry tiny = plane_superpixel(src, cv::Rect(30, 20, 1, 1), fronto, 1);
  EXPECT_LT(max_sample_error(tiny, src, dst, fronto, o), 1e-9);
  o.expand_px = 2;
  EXPECT_LT(max_sample_error(tiny, src, dst, fronto, o), 1e-9);
  // The whole image: the fronto-parallel plane maps by a similarity for a
  // moving target.
  o.grid = 5;
  const SuperpixelGeometry all = plane_superpixel(src, cv::Rect(0, 0, 160, 120), fronto, 12);
  EXPECT_LT(max_sample_error(all, src, translated_target(src), fronto, o), 1e-3);
  EXPECT_LT(max_sample_error(all, src, dst, fronto, o), 2.0);
}

TEST(Swarp, PrepareBuildsEverySuperpixelInOrder) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  SourceView view;
  view.camera = src;
  for (int i = 0; i < 12; ++i)
    view.superpixels.push_back(plane_superpixel(src, cv::Rect(8 * i, 4 * i, 10, 8),
                                                plane_through(src, {8.0 * i, 4.0 * i}, 2 + i, 5), i % 4,
                                                static_cast<unsigned>(i)));
  const auto systems = prepare_swarp(view, {}, Solver::Prefactored);
  ASSERT_EQ(systems.size(), 12u);
  for (std::size_t i = 0; i < systems.size(); ++i) {
    const SwarpSystem one(view.superpixels[i], src, {}, Solver::Prefactored);
    EXPECT_EQ(systems[i].valid(), i % 4 != 0);
    EXPECT_EQ(systems[i].rest(), one.rest());
    const Solved a = solve(systems[i], src, dst), b = solve(one, src, dst);
    ASSERT_EQ(a.ok, b.ok);
    if (a.ok) {
      EXPECT_EQ(a.warped, b.warped);
    }
  }
}

TEST(Swarp, BadOptionsAreNamed) {
  const data::Camera src = source_camera();
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane_through(src, {70, 48}, 4, 0), 2);
  auto message = [&](WarpOptions o) {
    try {
      SwarpSystem(g, src, o, Solver::Prefactored);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  WarpOptions o;
  o.grid = 1;
  EXPECT_NE(message(o).find("grid = 1"), std::string::npos);
  o = {};
  o.regularization = 0;
  EXPECT_NE(message(o).find("regularization"), std::string::npos);
  o = {};
  o.shape_weight = -1;
  EXPECT_NE(message(o).find("shape_weight"), std::string::npos);
  o = {};
  o.expand_px = std::nan("");
  EXPECT_NE(message(o).find("expand_px"), std::string::npos);
}

TEST(Swarp, DepthOutliersAreLeftOutOfTheWarp) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 15, {1, 1, 0});
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  // Two MVS outliers at 1.5x the depth (the synthetic MVS's outlier model).
  g.samples[3].depth *= 1.5;
  g.samples[17].depth *= 1.5;
  WarpOptions light;
  light.shape_weight = 0.01;
  const SuperpixelGeometry clean = plane_superpixel(src, kBox, plane, 5);
  const double robust = max_sample_error(g, src, dst, plane, light);
  WarpOptions all = light;
  all.outlier_mad = 0;
  const double plain = max_sample_error(g, src, dst, plane, all);
  EXPECT_LT(robust, 0.1) << "the warp follows the inliers";
  EXPECT_GT(plain, 4 * robust) << "without the filter the outliers bend it";
  EXPECT_NEAR(max_sample_error(clean, src, dst, plane, light), max_sample_error(clean, src, dst, plane, all), 1e-9)
      << "exact samples are all kept";
  WarpOptions bad;
  bad.outlier_mad = -1;
  EXPECT_THROW(SwarpSystem(g, src, bad, Solver::PerFrame), std::invalid_argument);
}

TEST(Swarp, DepthFollowsASlantedPlaneAcrossTheMesh) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 4, 50, {0, 1, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  const SourceView view = one_superpixel_view(src, g);
  const SwarpSystem sys(g, src, {}, Solver::PerFrame);
  const SuperpixelMap m = map_superpixel(view, 0, Method::SWARP, dst, &sys);
  ASSERT_TRUE(m.valid());
  double lo = 1e300, hi = 0;
  for (const auto& s : g.samples) {
    const auto q = m.map(s.xy);
    ASSERT_TRUE(q);
    const double truth = true_map(src, dst, plane, s.xy).z();
    EXPECT_NEAR(q->z(), truth, 0.01 * truth);
    lo = std::min(lo, q->z());
    hi = std::max(hi, q->z());
  }
  EXPECT_GT(hi - lo, 0.05) << "a 50-degree plane is not drawn at one depth";
  const Patch p = m.patch();
  ASSERT_EQ(p.vertices.size(), 16u);
  for (const auto& v : p.vertices) EXPECT_GT(v.target[2], 0.0f);
}

TEST(Swarp, FoldedOrExplodedWarpsAreRefused) {
  const data::Camera src = source_camera();
  const TruePlane plane = plane_through(src, {70, 48}, 4, 0);
  const SwarpSystem sys(plane_superpixel(src, kBox, plane, 4), src, {}, Solver::PerFrame);
  const auto& rest = sys.rest();
  Eigen::VectorXd x(2 * static_cast<Eigen::Index>(rest.size()));
  for (std::size_t v = 0; v < rest.size(); ++v) x.segment<2>(2 * static_cast<Eigen::Index>(v)) = rest[v];
  // The source camera itself: the rest mesh is the right warp.
  EXPECT_TRUE(SwarpAccess::plausible(sys, x, src, src));
  Eigen::VectorXd folded = x;
  folded.segment<2>(0).swap(folded.segment<2>(2));  // vertices 0 and 1 swap places
  EXPECT_FALSE(SwarpAccess::plausible(sys, folded, src, src));
  const Eigen::Vector2d c = x.segment<2>(0);
  Eigen::VectorXd huge = x;
  for (Eigen::Index v = 0; v < huge.size() / 2; ++v)
    huge.segment<2>(2 * v) = c + 3.0 * (x.segment<2>(2 * v) - c);  // 9x the area
  EXPECT_FALSE(SwarpAccess::plausible(sys, huge, src, src));
  // The same 9x is what a 3x longer focal length gives: accepted there.
  data::Camera zoom = src;
  zoom.fx *= 3;
  zoom.fy *= 3;
  EXPECT_TRUE(SwarpAccess::plausible(sys, huge, src, zoom));
  WarpOptions bad;
  bad.max_area_ratio = 1.0;
  EXPECT_THROW(SwarpSystem(plane_superpixel(src, kBox, plane, 4), src, bad, Solver::PerFrame), std::invalid_argument);
}
