// PatchMatch stereo on textured planes seen by pinhole cameras, rendered
// here exactly (each pixel's ray meets the plane; the texture is smooth
// noise in the plane's own coordinates), so depth and normal are known at
// every pixel.
#include "ibrflow/mvs/patchmatch.h"
#include "plane_views.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

using namespace ibrflow;
using namespace ibrflow::mvs;
using Eigen::Vector3d;
using namespace ibrflow::test;

namespace {

data::Observation observed_in(int view) {
  data::Observation o;
  o.view = view;
  return o;
}

struct Accuracy {
  double depth_within = 0, normal_within = 0;  // shares of the interior pixels
};

// Shares of pixels at least `border` px inside the image within 0.5 % of the
// true depth and within 5 deg of the true normal (camera frame).
Accuracy accuracy(const DepthNormal& m, const cv::Mat& truth, const Plane& p, const data::Camera& c, int border = 10) {
  const Vector3d n_cam = (c.R * p.n).normalized();
  const Vector3d facing = n_cam.z() < 0 ? n_cam : -n_cam;
  int total = 0, depth_ok = 0, normal_ok = 0;
  for (int y = border; y < m.depth.rows - border; ++y)
    for (int x = border; x < m.depth.cols - border; ++x) {
      ++total;
      depth_ok += std::abs(m.depth.at<float>(y, x) / truth.at<float>(y, x) - 1) < 0.005;
      const cv::Vec3f& nv = m.normal.at<cv::Vec3f>(y, x);
      normal_ok += Vector3d(nv[0], nv[1], nv[2]).dot(facing) > std::cos(5 * M_PI / 180);
    }
  return {static_cast<double>(depth_ok) / total, static_cast<double>(normal_ok) / total};
}

}  // namespace

TEST(PatchMatch, FrontoParallelPlaneWithinHalfAPercentAndFiveDegrees) {
  const Plane p;
  cv::Mat truth;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"), &truth);
  const std::vector<StereoView> src = {p.render(camera_at({-0.4, 0, 0}, "a")), p.render(camera_at({0.4, 0, 0}, "b"))};
  const DepthNormal m = patchmatch(ref, src, 2, 20, PatchMatchOptions{});
  const Accuracy a = accuracy(m, truth, p, ref.camera);
  EXPECT_GT(a.depth_within, 0.9);
  EXPECT_GT(a.normal_within, 0.9);
  EXPECT_LT(cv::mean(m.cost)[0], 0.2);
}

TEST(PatchMatch, SlantedPlaneWithinHalfAPercentAndFiveDegrees) {
  Plane p;
  p.n = Vector3d(std::sin(40 * M_PI / 180), 0.1, -std::cos(40 * M_PI / 180)).normalized();
  cv::Mat truth;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"), &truth);
  // A street capture's baseline (a fifth of the depth): the plane's slant
  // changes the window's warp by pixels, not tenths of one.
  const std::vector<StereoView> src = {p.render(camera_at({-1.0, 0.05, 0}, "a", -6)),
                                       p.render(camera_at({1.0, -0.05, 0}, "b", 6))};
  const DepthNormal m = patchmatch(ref, src, 2, 20, PatchMatchOptions{});
  const Accuracy a = accuracy(m, truth, p, ref.camera);
  EXPECT_GT(a.depth_within, 0.9);
  EXPECT_GT(a.normal_within, 0.85);
}

TEST(PatchMatch, TwoViewsOnlyStillMatch) {
  const Plane p;
  cv::Mat truth;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"), &truth);
  const DepthNormal m = patchmatch(ref, {p.render(camera_at({0.4, 0, 0}, "b"))}, 2, 20, PatchMatchOptions{});
  // The left strip the source does not see has no match; measure the rest.
  EXPECT_GT(accuracy(m, truth, p, ref.camera, 20).depth_within, 0.85);
}

TEST(PatchMatch, TexturelessPixelsCostTheMostNotAConfidentDepth) {
  Plane p;
  p.flat_r = 0.6;  // a flat disc at the image centre, about 36 px across
  cv::Mat truth;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"), &truth);
  const std::vector<StereoView> src = {p.render(camera_at({-0.4, 0, 0}, "a")), p.render(camera_at({0.4, 0, 0}, "b"))};
  const PatchMatchOptions o;
  const DepthNormal m = patchmatch(ref, src, 2, 20, o);
  // Inside the disc, beyond the window's reach of texture, nothing matches.
  int flat = 0, costly = 0;
  for (int y = kH / 2 - 8; y <= kH / 2 + 8; ++y)
    for (int x = kW / 2 - 8; x <= kW / 2 + 8; ++x) {
      ++flat;
      costly += m.cost.at<float>(y, x) >= o.cost_max - 1e-6;
    }
  EXPECT_GT(costly, 0.9 * flat);
  EXPECT_LT(m.cost.at<float>(15, 15), 0.3) << "textured pixels still match";
}

TEST(PatchMatch, ASourceThatSeesNothingOfTheReferenceGivesNoMatch) {
  const Plane p;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"));
  // Looking the other way: no plane point of the reference projects into it.
  StereoView away = p.render(camera_at({0, 0, 0}, "away"));
  away.camera = camera_at({0, 0, 0}, "away", 180);
  const PatchMatchOptions o;
  const DepthNormal m = patchmatch(ref, {away}, 2, 20, o);
  EXPECT_NEAR(cv::mean(m.cost)[0], o.cost_max, 1e-6);
}

TEST(PatchMatch, GeometricPassKeepsTheDepthAndAgreesWithTheSources) {
  const Plane p;
  const std::vector<data::Camera> cams = {camera_at({0, 0, 0}, "ref"), camera_at({-0.4, 0, 0}, "a"),
                                          camera_at({0.4, 0, 0}, "b")};
  std::vector<StereoView> views;
  cv::Mat truth;
  for (const auto& c : cams) views.push_back(p.render(c, views.empty() ? &truth : nullptr));
  std::vector<DepthNormal> first;
  for (std::size_t v = 0; v < views.size(); ++v) {
    std::vector<StereoView> src;
    for (std::size_t s = 0; s < views.size(); ++s)
      if (s != v) src.push_back(views[s]);
    first.push_back(patchmatch(views[v], src, 2, 20, PatchMatchOptions{}));
  }
  PatchMatchOptions o;
  o.iterations = 2;
  const DepthNormal second = patchmatch(views[0], {views[1], views[2]}, 2, 20, o, &first[0], {&first[1], &first[2]});
  EXPECT_GE(accuracy(second, truth, p, cams[0]).depth_within,
            accuracy(first[0], truth, p, cams[0]).depth_within - 0.01);
  // The true plane reprojects through the sources' maps within a pixel: the
  // geometric term adds little to a matched pixel's cost.
  EXPECT_LT(cv::mean(second.cost)[0], cv::mean(first[0].cost)[0] + 0.3 * 0.5);
}

TEST(PatchMatch, PlaneCostIsLowestAtTheTruePlane) {
  const Plane p;
  cv::Mat truth;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"), &truth);
  const std::vector<StereoView> src = {p.render(camera_at({0.4, 0, 0}, "b"))};
  const PatchMatchOptions o;
  const double d = truth.at<float>(60, 100);
  const double at_truth = plane_cost(ref, src, 100, 60, d, {0, 0, -1}, o);
  EXPECT_LT(at_truth, 0.05);
  EXPECT_GT(plane_cost(ref, src, 100, 60, d * 1.1, {0, 0, -1}, o), at_truth + 0.1);
  EXPECT_GT(plane_cost(ref, src, 100, 60, d, Vector3d(0.6, 0, -0.8), o), at_truth);
  EXPECT_EQ(plane_cost(ref, src, 100, 60, -1, {0, 0, -1}, o), o.cost_max) << "a plane behind the camera";
  const Vector3d ray((100.5 - 80) / 150, (60.5 - 60) / 150, 1);
  EXPECT_EQ(plane_cost(ref, src, 100, 60, d, ray.cross(Vector3d::UnitY()), o), o.cost_max) << "a plane seen edge-on";
}

// The cost by its definition, in double: each window pixel's ray meets the
// plane, the point projects into the source, bilinear grey there (pixel
// centres at i + 0.5), 1 - bilateral-weighted NCC. The matcher computes
// it through the plane's homography, four samples at a time in float.
double ncc_cost_by_definition(const StereoView& ref, const StereoView& src, int x, int y, double d, const Vector3d& n,
                              const PatchMatchOptions& o) {
  const Eigen::Matrix3d Kinv = ref.camera.K().inverse();
  const Vector3d X0 = d * (Kinv * Vector3d(x + 0.5, y + 0.5, 1));  // reference camera frame
  const float centre = ref.grey.at<float>(y, x);
  double sw = 0, sa = 0, saa = 0, sb = 0, sbb = 0, sab = 0;
  for (int dy = -o.window_radius; dy <= o.window_radius; dy += o.window_step)
    for (int dx = -o.window_radius; dx <= o.window_radius; dx += o.window_step) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= ref.grey.cols || yy >= ref.grey.rows) continue;
      const Vector3d ray = Kinv * Vector3d(xx + 0.5, yy + 0.5, 1);
      const Vector3d Xr = (n.dot(X0) / n.dot(ray)) * ray;
      const Vector3d Xw = ref.camera.R.transpose() * (Xr - ref.camera.t);
      const Vector3d q = src.camera.K() * src.camera.to_camera(Xw);
      const double u = q.x() / q.z() - 0.5, v = q.y() / q.z() - 0.5;
      if (!(u >= 0 && v >= 0 && u <= src.grey.cols - 1 && v <= src.grey.rows - 1)) return o.cost_max;
      const int u0 = std::min(static_cast<int>(u), src.grey.cols - 2),
                v0 = std::min(static_cast<int>(v), src.grey.rows - 2);
      const double fu = u - u0, fv = v - v0;
      const auto g = [&](int r, int c) { return static_cast<double>(src.grey.at<float>(r, c)); };
      const double b = (1 - fv) * ((1 - fu) * g(v0, u0) + fu * g(v0, u0 + 1)) +
                       fv * ((1 - fu) * g(v0 + 1, u0) + fu * g(v0 + 1, u0 + 1));
      const double a = ref.grey.at<float>(yy, xx);
      const double w = std::exp(-(a - centre) * (a - centre) / (2 * o.sigma_colour * o.sigma_colour) -
                                (dx * dx + dy * dy) / (2 * o.sigma_spatial * o.sigma_spatial));
      sw += w, sa += w * a, saa += w * a * a, sb += w * b, sbb += w * b * b, sab += w * a * b;
    }
  const double ma = sa / sw, mb = sb / sw;
  const double ncc = (sab / sw - ma * mb) / std::sqrt((saa / sw - ma * ma) * (sbb / sw - mb * mb));
  return std::clamp(1 - ncc, 0.0, o.cost_max);
}

TEST(PatchMatch, PlaneCostIsTheBilateralNccOfTheWarpedWindow) {
  Plane p;
  p.n = Eigen::AngleAxisd(0.5, Vector3d::UnitY()) * Vector3d(0, 0, -1);
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"));
  const StereoView src = p.render(camera_at({0.4, 0.1, 0}, "b", 3));
  // Off the true plane too, so the NCC is not near 1 everywhere.
  const Vector3d n = Eigen::AngleAxisd(0.3, Vector3d::UnitX()) * Vector3d(0.2, 0, -1).normalized();
  int compared = 0;
  for (int step : {1, 2, 3}) {
    PatchMatchOptions o;
    o.window_step = step;  // 121, 36 and 16 samples: whole and partial lanes
    for (const auto& [x, y] : std::vector<std::pair<int, int>>{{80, 60}, {2, 3}, {150, 100}, {41, 117}})
      for (double d : {4.0, 5.0, 6.5}) {
        const double want = ncc_cost_by_definition(ref, src, x, y, d, n, o);
        EXPECT_NEAR(plane_cost(ref, {src}, x, y, d, n, o), want, 2e-4)
            << "step " << step << " at " << x << ", " << y << " depth " << d;
        compared += want < o.cost_max;
      }
  }
  EXPECT_GT(compared, 20) << "most windows should fall inside the source";
}

TEST(PatchMatch, BadInputIsNamed) {
  const Plane p;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"));
  const StereoView src = p.render(camera_at({0.4, 0, 0}, "b"));
  EXPECT_THROW(patchmatch(ref, {}, 2, 20, PatchMatchOptions{}), std::invalid_argument);
  EXPECT_THROW(patchmatch(ref, {src}, 0, 20, PatchMatchOptions{}), std::invalid_argument);
  EXPECT_THROW(patchmatch(ref, {src}, 5, 5, PatchMatchOptions{}), std::invalid_argument);
  StereoView wrong = src;
  wrong.grey = cv::Mat(10, 10, CV_32F, cv::Scalar(0));
  EXPECT_THROW(patchmatch(ref, {wrong}, 2, 20, PatchMatchOptions{}), std::invalid_argument);
  StereoView bytes = src;
  src.grey.convertTo(bytes.grey, CV_8U, 255);
  EXPECT_THROW(patchmatch(ref, {bytes}, 2, 20, PatchMatchOptions{}), std::invalid_argument);
}

TEST(PatchMatch, ACancelledSweepStops) {
  const Plane p;
  const StereoView ref = p.render(camera_at({0, 0, 0}, "ref"));
  int sweeps = 0;
  EXPECT_THROW(patchmatch(ref, {p.render(camera_at({0.4, 0, 0}, "b"))}, 2, 20, PatchMatchOptions{}, nullptr, {},
                          [&] {
                            if (++sweeps == 2) throw std::runtime_error("cancelled");
                          }),
               std::runtime_error);
  EXPECT_EQ(sweeps, 2);
}

TEST(Sources, SharedPointsWithAWideAngleComeFirstAndDepthRangeSpansThem) {
  data::Scene s;
  for (int i = 0; i < 4; ++i) s.cameras.push_back(camera_at({0.5 * i, 0, 0}, "v" + std::to_string(i)));
  s.cameras.push_back(camera_at({0, 0, 0}, "behind", 180));
  for (int k = 0; k < 50; ++k) {
    data::ScenePoint pt;
    pt.X = Vector3d(0.02 * k - 0.5, 0, 4 + 0.04 * k);
    for (int v : {0, 2}) pt.track.push_back(observed_in(v));
    if (k % 5 == 0) pt.track.push_back(observed_in(3));
    if (k % 2 == 0) pt.track.push_back(observed_in(1));
    s.points.push_back(pt);
  }
  const auto src = choose_sources(s, 0, 2);
  ASSERT_EQ(src.size(), 2U);
  EXPECT_EQ(src[0], 2) << "all 50 points shared, each at a full-weight angle";
  EXPECT_EQ(src[1], 1) << "25 shared";
  const auto [lo, hi] = depth_range(s, 0);
  EXPECT_LT(lo, 4.0);
  EXPECT_GT(hi, 5.96);
  EXPECT_EQ(depth_range(s, 4).first, 0) << "a view that sees no point has no range";
  s.points.clear();
  const auto near = choose_sources(s, 0, 8);
  EXPECT_EQ(near, (std::vector<int>{1, 2, 3})) << "nearest first, the one facing away left out";
}
