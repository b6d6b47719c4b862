// Plane fitting on constructed samples with known planes.
#include "ibrflow/planes/plane_fit.h"
#include "ibrflow_test/grid_view.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <numbers>
#include <random>

using namespace ibrflow;
using namespace ibrflow::planes;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const Intrinsics kK{500, 500, 320, 240};

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of |a×b| and a.b stays accurate for tiny angles, unlike acos.
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

bool finite(const data::SuperpixelPlane& p) {
  return p.n.allFinite() && std::isfinite(p.d) && std::isfinite(p.median_depth) && std::isfinite(p.stability);
}

struct PlaneCase {
  std::vector<data::DepthSample> samples;
  Footprint fp;
  Eigen::Vector3d n;  // true normal, away from the camera
  double d = 0;
};

// Samples on a plane through the point at `depth` behind pixel `centre`,
// tilted by `tilt_deg` from facing the viewing ray; a square patch of
// half-size `half` (scene units), depth noise as a fraction of depth.
PlaneCase plane_case(double tilt_deg, int count, double noise = 0, double depth = 5, double half = 0.1,
                     Eigen::Vector2d centre = {330.5, 250.5}, unsigned seed = 3) {
  PlaneCase c;
  const Eigen::Vector3d r = kK.ray(centre);
  const Eigen::Vector3d P0 = kK.unproject(centre, depth);
  const Eigen::Vector3d u = r.cross(Eigen::Vector3d(0, 1, 0)).normalized();
  c.n = (std::cos(tilt_deg * kDeg) * r + std::sin(tilt_deg * kDeg) * u).normalized();
  c.d = -c.n.dot(P0);
  const Eigen::Vector3d e1 = c.n.cross(u).normalized();  // ⊥ to the ray: seen at full size
  const Eigen::Vector3d e2 = c.n.cross(e1).normalized();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-half, half);
  std::normal_distribution<double> gauss(0, 1);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d X = P0 + uni(rng) * e1 + uni(rng) * e2;
    data::DepthSample s;
    s.xy = {kK.fx * X.x() / X.z() + kK.cx, kK.fy * X.y() / X.z() + kK.cy};
    s.depth = X.z() * (1 + noise * gauss(rng));
    c.samples.push_back(s);
    lo = lo.cwiseMin(s.xy);
    hi = hi.cwiseMax(s.xy);
  }
  c.fp.centroid = centre;
  c.fp.hull = {{lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()}, {lo.x(), hi.y()}};
  c.fp.contour_distance =
      std::max(0.5, std::min({centre.x() - lo.x(), hi.x() - centre.x(), centre.y() - lo.y(), hi.y() - centre.y()}));
  return c;
}

}  // namespace

TEST(Planes, ExactSamplesRecoverThePlane) {
  for (const double tilt : {0.0, 20.0, 45.0, 60.0}) {
    const PlaneCase c = plane_case(tilt, 40);
    const PlaneFit f = fit_plane(c.samples, c.fp, kK, {}, 1);
    ASSERT_EQ(f.reject, Reject::None) << tilt << ": " << to_string(f.reject);
    EXPECT_TRUE(f.plane.flags & data::kPlaneValid);
    EXPECT_TRUE(f.plane.flags & data::kFrontoValid);
    EXPECT_FALSE(f.plane.flags & data::kDepthSynthetic);
    EXPECT_LT(angle_between(f.plane.n, c.n), 1e-6) << tilt;
    EXPECT_NEAR(f.plane.d, c.d, 1e-6) << tilt;
    EXPECT_NEAR(f.plane.n.norm(), 1.0, 1e-12);
    EXPECT_EQ(f.plane.inliers, 40) << tilt;
    EXPECT_LT(f.plane.stability, 1e-6);
    EXPECT_NEAR(f.grazing_deg, tilt, 1e-4);
  }
}

TEST(Planes, NoisySamplesRecoverThePlaneWithinTolerance) {
  const PlaneCase c = plane_case(35, 200, 0.0005);
  const PlaneFit f = fit_plane(c.samples, c.fp, kK, {}, 1);
  ASSERT_EQ(f.reject, Reject::None) << to_string(f.reject);
  EXPECT_LT(angle_between(f.plane.n, c.n), 3 * kDeg);
  EXPECT_GT(f.plane.inliers, 150);
}

TEST(Planes, OutliersDoNotTiltThePlane) {
  PlaneCase c = plane_case(25, 60);
  // A quarter of the samples 2 % in front of the plane: inside the sphere,
  // outside tau, so only RANSAC's score can reject them.
  for (std::size_t i = 0; i < c.samples.size(); i += 4) c.samples[i].depth *= 0.98;
  const PlaneFit f = fit_plane(c.samples, c.fp, kK, {}, 1);
  ASSERT_EQ(f.reject, Reject::None);
  EXPECT_LT(angle_between(f.plane.n, c.n), 1e-6);
  EXPECT_EQ(f.plane.inliers, 45);
}

TEST(Planes, SphereFilterKeepsTheMajorityDepthCluster) {
  // A fronto-parallel superpixel: 12 samples at depth 5, 8 at depth 8,
  // interleaved in the image (a depth edge inside the segment).
  const Eigen::Vector2d centre(330.5, 250.5);
  Footprint fp;
  fp.centroid = centre;
  fp.hull = {{320.5, 240.5}, {340.5, 240.5}, {340.5, 260.5}, {320.5, 260.5}};
  fp.contour_distance = 10;
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector2d> px;
  std::vector<data::DepthSample> samples;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-9, 9);
  for (int i = 0; i < 20; ++i) {
    data::DepthSample s;
    s.xy = centre + Eigen::Vector2d(u(rng), u(rng));
    s.depth = i % 5 < 3 ? 5.0 : 8.0;
    samples.push_back(s);
    px.push_back(s.xy);
    pts.push_back(kK.unproject(s.xy, s.depth));
  }
  const std::vector<double> w(20, 1.0);
  const std::vector<int> keep = sphere_filter(pts, px, w, fp, kK, 2.0);
  ASSERT_EQ(keep.size(), 12u);
  for (const int i : keep) EXPECT_EQ(samples[static_cast<std::size_t>(i)].depth, 5.0);
  // The plane is the front one, fronto-parallel.
  const PlaneFit f = fit_plane(samples, fp, kK, {}, 1);
  ASSERT_EQ(f.reject, Reject::None) << to_string(f.reject);
  EXPECT_EQ(f.filtered, 12);
  EXPECT_LT(angle_between(f.plane.n, {0, 0, 1}), 1e-6);
  EXPECT_NEAR(f.plane.d, -5.0, 1e-9);
  // Without the filter the two depths make one slanted or unstable fit.
  PlaneParams off;
  off.sphere_radius_factor = 0;
  off.sigma = 1;
  const PlaneFit g = fit_plane(samples, fp, kK, off, 1);
  EXPECT_FALSE(g.reject == Reject::None && angle_between(g.plane.n, {0, 0, 1}) < 1e-3);
}

TEST(Planes, GeometricMedianIsRobustAndGuarded) {
  std::vector<Eigen::Vector3d> p{{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {100, 100, 100}};
  const std::vector<double> w(p.size(), 1.0);
  const Eigen::Vector3d m = weighted_geometric_median(p, w);
  ASSERT_TRUE(m.allFinite());
  EXPECT_LT((m - Eigen::Vector3d(0, 0, 1)).norm(), 1e-6);  // sits on the repeated sample
  const std::vector<double> none(p.size(), 0.0);
  EXPECT_EQ(weighted_geometric_median(p, none), Eigen::Vector3d::Zero());
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(weighted_geometric_median(same, std::vector<double>(4, 1.0)), Eigen::Vector3d(1, 2, 3));
  // Weights move it: a heavy sample wins.
  std::vector<double> heavy(p.size(), 1.0);
  heavy.back() = 100;
  EXPECT_LT((weighted_geometric_median(p, heavy) - p.back()).norm(), 1e-6);
}

TEST(Planes, ZeroToThreeCollinearSamplesGiveNoPlane) {
  data::DepthSample s;
  s.xy = {330.5, 250.5};
  s.depth = 4;
  const Footprint fp = plane_case(0, 4).fp;
  std::vector<data::DepthSample> v;
  const PlaneFit f0 = fit_plane(v, fp, kK, {}, 1);
  EXPECT_EQ(f0.reject, Reject::NoSamples);
  EXPECT_EQ(f0.plane.flags, data::kPlaneNone);
  EXPECT_TRUE(finite(f0.plane));
  for (int k = 1; k <= 3; ++k) {
    v.push_back(s);
    s.xy += Eigen::Vector2d(2, 1);  // along one image line, same depth: collinear in 3D
    const PlaneFit f = fit_plane(v, fp, kK, {}, 1);
    EXPECT_FALSE(f.plane.flags & data::kPlaneValid) << k;
    EXPECT_TRUE(f.plane.flags & data::kFrontoValid) << k;
    EXPECT_EQ(f.reject, k < 3 ? Reject::TooFewSamples : Reject::Degenerate) << k;
    EXPECT_TRUE(finite(f.plane)) << k;
    EXPECT_DOUBLE_EQ(f.plane.median_depth, 4.0);
    EXPECT_EQ(f.plane.n, Eigen::Vector3d(0, 0, 1));
    EXPECT_DOUBLE_EQ(f.plane.d, -4.0);
  }
  // Many collinear samples: every minimal set is degenerate.
  for (int k = 0; k < 30; ++k) {
    v.push_back(s);
    s.xy += Eigen::Vector2d(0.2, 0.1);
  }
  const PlaneFit many = fit_plane(v, fp, kK, {}, 1);
  EXPECT_EQ(many.reject, Reject::Degenerate);
  EXPECT_TRUE(finite(many.plane));
  // Three samples not on a line make an exact plane.
  const PlaneCase three = plane_case(20, 3);
  EXPECT_EQ(fit_plane(three.samples, three.fp, kK, {}, 1).reject, Reject::None);
}

TEST(Planes, GrazingPlanesAreRejected) {
  const PlaneCase steep = plane_case(89, 40, 0, 5, 0.02);
  const PlaneFit f = fit_plane(steep.samples, steep.fp, kK, {}, 1);
  EXPECT_EQ(f.reject, Reject::Grazing) << to_string(f.reject);
  EXPECT_NEAR(f.grazing_deg, 89, 1e-3);
  EXPECT_FALSE(f.plane.flags & data::kPlaneValid);
  EXPECT_TRUE(f.plane.flags & data::kFrontoValid);
  const PlaneCase ok = plane_case(30, 40);
  const PlaneFit g = fit_plane(ok.samples, ok.fp, kK, {}, 1);
  EXPECT_EQ(g.reject, Reject::None);
  EXPECT_NEAR(g.grazing_deg, 30, 1e-4);
  PlaneParams strict;
  strict.max_grazing_deg = 25;
  EXPECT_EQ(fit_plane(ok.samples, ok.fp, kK, strict, 1).reject, Reject::Grazing);
  EXPECT_DOUBLE_EQ(grazing_angle_deg({0, 0, 1}, {0, 0, 2}), 0.0);
  EXPECT_DOUBLE_EQ(grazing_angle_deg({0, 0, -1}, {0, 0, 1}), 0.0);
  EXPECT_DOUBLE_EQ(grazing_angle_deg({1, 0, 0}, {0, 0, 1}), 90.0);
  EXPECT_DOUBLE_EQ(grazing_angle_deg({0, 0, 0}, {0, 0, 1}), 90.0);
}

TEST(Planes, NonPlanarBlobIsUnstable) {
  std::vector<data::DepthSample> v;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d X = kK.unproject({330.5, 250.5}, 5) + Eigen::Vector3d(u(rng), u(rng), u(rng));
    data::DepthSample s;
    s.xy = {kK.fx * X.x() / X.z() + kK.cx, kK.fy * X.y() / X.z() + kK.cy};
    s.depth = X.z();
    v.push_back(s);
  }
  PlaneParams p;
  p.sigma = 1;  // everything is an inlier: only the stability test can say no
  p.sphere_radius_factor = 0;
  const PlaneFit f = fit_plane(v, plane_case(0, 4).fp, kK, p, 1);
  EXPECT_EQ(f.reject, Reject::Unstable);
  EXPECT_GT(f.plane.stability, 0.3);
  EXPECT_TRUE(f.plane.flags & data::kFrontoValid);
}

TEST(Planes, ExtremeSigmaGivesNoNaN) {
  const PlaneCase c = plane_case(30, 80, 0.001);
  for (const double sigma :
       {0.0, 1e-300, 1e-12, 1e-3, 1e300, std::numeric_limits<double>::max(), std::numeric_limits<double>::infinity()}) {
    PlaneParams p;
    p.sigma = sigma;
    const PlaneFit f = fit_plane(c.samples, c.fp, kK, p, 1);
    EXPECT_TRUE(finite(f.plane)) << sigma;
    EXPECT_NEAR(f.plane.n.norm(), 1.0, 1e-9) << sigma;
    EXPECT_GE(f.plane.inliers, 3) << sigma;
    if (sigma >= 1e300) {
      EXPECT_EQ(f.reject, Reject::None) << sigma;
      EXPECT_EQ(f.plane.inliers, 80) << sigma;  // tau = inf: all are inliers
      EXPECT_LT(angle_between(f.plane.n, c.n), 3 * kDeg) << sigma;
    }
  }
}

TEST(Planes, WeightsAndFlags) {
  PlaneCase c = plane_case(10, 30);
  for (auto& s : c.samples) s.flags = data::kSampleSynthetic;
  const PlaneFit f = fit_plane(c.samples, c.fp, kK, {}, 1);
  EXPECT_TRUE(f.plane.flags & data::kDepthSynthetic);
  c.samples[0].flags = data::kSampleReal;
  EXPECT_FALSE(fit_plane(c.samples, c.fp, kK, {}, 1).plane.flags & data::kDepthSynthetic);
  // Zero-weight, non-finite and non-positive samples are not used.
  for (std::size_t i = 0; i + 3 < c.samples.size(); ++i) {
    if (i % 3 == 0) c.samples[i].weight = 0;
    if (i % 3 == 1) c.samples[i].depth = -1;
    if (i % 3 == 2) c.samples[i].xy.x() = std::nan("");
  }
  const PlaneFit g = fit_plane(c.samples, c.fp, kK, {}, 1);
  EXPECT_EQ(g.usable, 3);
  EXPECT_TRUE(finite(g.plane));
}

namespace {

// Every superpixel of a grid view sees the same tilted plane.
data::DepthSampleView plane_samples(const data::SuperpixelView& v, const data::Camera& cam, const Eigen::Vector3d& n,
                                    double d, int per, unsigned seed) {
  data::DepthSampleView s{v.name, {}};
  std::mt19937 rng(seed);
  const Intrinsics K = Intrinsics::of(cam);
  for (const auto& sp : v.superpixels) {
    std::uniform_real_distribution<double> ux(sp.bbox.x, sp.bbox.x + sp.bbox.width);
    std::uniform_real_distribution<double> uy(sp.bbox.y, sp.bbox.y + sp.bbox.height);
    for (int k = 0; k < per; ++k) {
      data::DepthSample x;
      x.superpixel = sp.id;
      x.xy = {ux(rng), uy(rng)};
      const Eigen::Vector3d r = K.unproject(x.xy, 1);
      x.depth = -d / n.dot(r);
      s.samples.push_back(x);
    }
  }
  return s;
}

data::Camera camera(int w, int h) {
  data::Camera c;
  c.width = w, c.height = h;
  c.fx = c.fy = 0.8 * w;
  c.cx = w / 2.0, c.cy = h / 2.0;
  return c;
}

}  // namespace

TEST(Planes, FootprintsFromLabelsAndBoxes) {
  auto v = test::grid_view(3, 2, 20, 10);
  const auto fl = footprints(v);
  ASSERT_EQ(fl.size(), 6u);
  EXPECT_DOUBLE_EQ(fl[4].contour_distance, std::hypot(0.5, 4.5));  // centroid on a pixel corner
  EXPECT_EQ(fl[4].hull.size(), 4u);
  v.labels = cv::Mat();
  const auto fb = footprints(v);
  EXPECT_DOUBLE_EQ(fb[4].contour_distance, 5.0);
  EXPECT_EQ(fb[4].hull.size(), 4u);
}

TEST(Planes, ViewOfOneSuperpixel) {
  const auto v = test::grid_view(1, 1, 64, 48);
  const auto cam = camera(64, 48);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  PlaneStats st;
  const auto out = estimate_planes(v, plane_samples(v, cam, n, -3, 30, 1), cam, {}, &st);
  ASSERT_EQ(out.planes.size(), 1u);
  EXPECT_TRUE(out.planes[0].flags & data::kPlaneValid);
  EXPECT_LT(angle_between(out.planes[0].n, n), 1e-6);
  EXPECT_EQ(st.valid, 1);
  const auto empty = estimate_planes(v, {v.name, {}}, cam, {}, &st);
  EXPECT_EQ(empty.planes[0].flags, data::kPlaneNone);
  EXPECT_EQ(st.none, 1);
}

TEST(Planes, ViewOfFiftyThousandSuperpixels) {
  const auto v = test::grid_view(250, 200, 4, 4);
  const auto cam = camera(1000, 800);
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, 0.1, 1).normalized();
  PlaneStats st;
  const auto out = estimate_planes(v, plane_samples(v, cam, n, -4, 5, 2), cam, {}, &st);
  ASSERT_EQ(out.planes.size(), 50000u);
  EXPECT_EQ(st.superpixels, 50000);
  EXPECT_EQ(st.valid + st.fronto_only + st.none, 50000);
  EXPECT_GT(st.valid, 45000);
  for (const auto& p : out.planes) ASSERT_TRUE(finite(p));
}

TEST(Planes, Deterministic) {
  const auto v = test::grid_view(8, 6, 16, 16);
  const auto cam = camera(128, 96);
  auto s = plane_samples(v, cam, Eigen::Vector3d(0.1, 0.4, 1).normalized(), -2, 40, 3);
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 0.002);
  for (auto& x : s.samples) x.depth *= 1 + g(rng);
  const auto a = estimate_planes(v, s, cam, {});
  const auto b = estimate_planes(v, s, cam, {});
  data::PlaneView c;
  tbb::task_arena one(1);
  one.execute([&] { c = estimate_planes(v, s, cam, {}); });
  for (std::size_t i = 0; i < a.planes.size(); ++i) {
    EXPECT_EQ(a.planes[i].n, b.planes[i].n);
    EXPECT_EQ(a.planes[i].d, b.planes[i].d);
    EXPECT_EQ(a.planes[i].n, c.planes[i].n);
    EXPECT_EQ(a.planes[i].inliers, c.planes[i].inliers);
    EXPECT_EQ(a.planes[i].flags, c.planes[i].flags);
  }
}
