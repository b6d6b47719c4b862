// The street renders deterministically and its ground truth is consistent:
// depth reprojects between views, known points land on their material, and
// no pixel holds NaN.
#include "fixture.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

using namespace ibrflow;
using namespace ibrflow::scene_synthetic;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

double differing_fraction(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff = diff.reshape(1);
  return static_cast<double>(cv::countNonZero(diff)) / static_cast<double>(diff.total());
}

// GT depth at continuous pixel q: bilinear where the four pixels around q
// are one surface, else the pixel that contains q.
double depth_at(const cv::Mat& depth, const Vector2d& q) {
  const double fx = q.x() - 0.5, fy = q.y() - 0.5;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  if (x0 >= 0 && y0 >= 0 && x0 + 1 < depth.cols && y0 + 1 < depth.rows) {
    const double a = depth.at<float>(y0, x0), b = depth.at<float>(y0, x0 + 1), c = depth.at<float>(y0 + 1, x0),
                 d = depth.at<float>(y0 + 1, x0 + 1);
    const double lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
    if (lo > 0 && hi < lo * 1.02) {
      const double ax = fx - x0, ay = fy - y0;
      return (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
    }
  }
  const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
  if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) return 0;
  return depth.at<float>(y, x);
}

Vector3d unproject(const data::Camera& c, const Vector2d& p, double z) {
  const Vector3d xc((p.x() - c.cx) / c.fx * z, (p.y() - c.cy) / c.fy * z, z);
  return c.R.transpose() * (xc - c.t);
}

data::Camera look_at(const Vector3d& eye, const Vector3d& target, int size, double f) {
  data::Camera c;
  c.width = c.height = size;
  c.fx = c.fy = f;
  c.cx = c.cy = 0.5 * size;
  const Vector3d fwd = (target - eye).normalized(), right = fwd.cross(Vector3d::UnitZ()).normalized();
  c.R.row(0) = right.transpose();
  c.R.row(1) = fwd.cross(right).transpose();
  c.R.row(2) = fwd.transpose();
  c.t = -c.R * eye;
  return c;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

TEST(Render, SameSeedIsIdenticalOtherSeedDiffers) {
  const StreetSpec s1 = fixture::small_spec(1), s2 = fixture::small_spec(2);
  const SceneModel a = build_street(s1), b = build_street(s1), c = build_street(s2);
  ASSERT_EQ(a.textures.size(), b.textures.size());
  for (std::size_t i = 0; i < a.textures.size(); ++i) EXPECT_EQ(a.textures[i].rgba, b.textures[i].rgba) << i;
  const auto path1 = street_path(s1), path2 = street_path(s2);
  Renderer ra(a), rb(b), rc(c);
  for (int v : {0, 5, 11}) {
    const auto& cam = path1[static_cast<std::size_t>(v)].camera;
    const ViewRender x = ra.render(cam), y = rb.render(cam);
    EXPECT_EQ(cv::norm(x.rgb, y.rgb, cv::NORM_INF), 0.0) << v;
    EXPECT_EQ(cv::norm(x.depth, y.depth, cv::NORM_INF), 0.0) << v;
    EXPECT_EQ(cv::norm(x.normal, y.normal, cv::NORM_INF), 0.0) << v;
    EXPECT_EQ(cv::norm(x.material, y.material, cv::NORM_INF), 0.0) << v;
    // Another seed: other textures, car colour and leaves from other cameras.
    const ViewRender z = rc.render(path2[static_cast<std::size_t>(v)].camera);
    EXPECT_GT(differing_fraction(x.rgb, z.rgb), 0.3) << v;
    EXPECT_NE(path1[static_cast<std::size_t>(v)].camera.t, path2[static_cast<std::size_t>(v)].camera.t);
  }
}

TEST(Render, DepthReprojectsBetweenViews) {
  const Generated& g = fixture::small_scene();
  std::vector<double> err;
  std::size_t tried = 0;
  for (std::size_t i = 0; i < g.path.size(); ++i)
    for (std::size_t j : {i + 1, i + 3}) {
      if (j >= g.path.size()) continue;
      const data::Camera &ci = g.path[i].camera, &cj = g.path[j].camera;
      const cv::Mat &di = g.renders[i].depth, &dj = g.renders[j].depth;
      for (int y = 0; y < di.rows; y += 2)
        for (int x = 0; x < di.cols; x += 2) {
          const double d = di.at<float>(y, x);
          if (!(d > 0)) continue;
          ++tried;
          const Vector2d p(x + 0.5, y + 0.5);
          const Vector3d X = unproject(ci, p, d);
          Vector2d q;
          double zj = 0;
          if (!cj.project(X, q, &zj) || q.x() < 0 || q.y() < 0 || q.x() >= cj.width || q.y() >= cj.height) continue;
          const double dq = depth_at(dj, q);
          if (!(dq > 0) || std::abs(dq - zj) > 0.01 * zj) continue;  // occluded in j
          Vector2d back;
          ASSERT_TRUE(ci.project(unproject(cj, q, dq), back));
          err.push_back((back - p).norm());
        }
    }
  ASSERT_GT(err.size(), tried / 3) << "too few pixels visible in the other view";
  const double med = percentile(err, 0.5), p90 = percentile(err, 0.9);
  double mean = 0;
  for (double e : err) mean += e / static_cast<double>(err.size());
  std::printf(
      "[reprojection] %zu of %zu pixels visible in view i+1 / i+3: median %.4f px, mean %.4f px, "
      "90th percentile %.4f px\n",
      err.size(), tried, med, mean, p90);
  ::testing::Test::RecordProperty("reprojection_median_px", std::to_string(med));
  EXPECT_LT(med, 0.5);
}

TEST(Render, ReprojectionTestSeesAHalfPixelShift) {
  // The check above is not vacuous: unprojecting with the principal point
  // half a pixel off (the classic pixel-centre mistake) is caught.
  const Generated& g = fixture::small_scene();
  std::vector<double> err;
  for (std::size_t i = 0; i + 1 < g.path.size(); ++i) {
    data::Camera ci = g.path[i].camera;
    const data::Camera& cj = g.path[i + 1].camera;
    data::Camera wrong = ci;
    wrong.cx += 0.5;
    for (int y = 0; y < ci.height; y += 4)
      for (int x = 0; x < ci.width; x += 4) {
        const double d = g.renders[i].depth.at<float>(y, x);
        if (!(d > 0)) continue;
        const Vector2d p(x + 0.5, y + 0.5);
        Vector2d q, back;
        double zj = 0;
        if (!cj.project(unproject(wrong, p, d), q, &zj) || q.x() < 0 || q.y() < 0 || q.x() >= cj.width ||
            q.y() >= cj.height)
          continue;
        const double dq = depth_at(g.renders[i + 1].depth, q);
        if (!(dq > 0) || std::abs(dq - zj) > 0.01 * zj) continue;
        if (ci.project(unproject(cj, q, dq), back)) err.push_back((back - p).norm());
      }
  }
  std::printf("[reprojection] with the principal point 0.5 px off: median %.3f px\n", percentile(err, 0.5));
  EXPECT_GT(percentile(err, 0.5), 0.2);
}

TEST(Render, KnownPointsLandOnTheirMaterial) {
  const Generated& g = fixture::small_scene();
  struct Known {
    const char* what;
    Vector3d X;
    int material;
  };
  const Vector3d b0{3, 9, 0}, b1{14, 3.5, 0};
  const std::vector<Known> known = {{"brick facade", {-6.0, 9.0, 6.0}, kFacade},
                                    {"stone facade", b0 + 0.3 * (b1 - b0) + Vector3d(0, 0, 4.5), kFacade},
                                    {"pillar", {-2.6, 7.6 - 0.35, 4.0}, kPillar},
                                    {"road", {-3.0, 2.5, 0.0}, kGround},
                                    {"car rear", {-1.5, 4.4, 0.6}, kCarPaint},
                                    {"car side", {0.6, 3.5, 0.6}, kCarPaint},
                                    {"bush", {6.2, 5.6, 1.8}, kVegetation}};
  for (const auto& k : known) {
    int checked = 0;
    for (std::size_t v = 0; v < g.path.size(); ++v) {
      const data::Camera& c = g.path[v].camera;
      Vector2d q;
      double z = 0;
      if (!c.project(k.X, q, &z) || q.x() < 1 || q.y() < 1 || q.x() > c.width - 1 || q.y() > c.height - 1) continue;
      const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
      const double d = g.renders[v].depth.at<float>(y, x);
      // The bush is a cloud of leaves around the known point (its centre):
      // any leaf within its radius will do.
      const bool unoccluded = k.material == kVegetation ? std::abs(d - z) < 1.4 : std::abs(d - z) < 0.03 * z;
      if (!unoccluded) continue;
      EXPECT_EQ(g.renders[v].material.at<std::uint8_t>(y, x), k.material) << k.what << " in view " << v;
      ++checked;
    }
    EXPECT_GE(checked, 3) << k.what << " is visible in too few views";
  }
}

TEST(Render, DiffuseSurfacesLookTheSameFromEveryViewPaintAndGlassDoNot) {
  // Close-ups of one surface point from three directions 3 m away (level,
  // 30 deg above, 30 deg to the side), magnified so that texture filtering
  // plays no part: the mean luma of the centre block is the shading there.
  const Generated& g = fixture::small_scene();
  Renderer r(g.model);
  struct Probe {
    const char* what;
    Vector3d X, n;
    int material;
  };
  const std::vector<Probe> probes = {{"brick facade", {-6.0, 9.0, 6.0}, {0, -1, 0}, kFacade},
                                     {"pillar", {-2.6, 7.25, 3.0}, {0, -1, 0}, kPillar},
                                     {"car paint", {0.6, 3.5, 0.6}, {0, -1, 0}, kCarPaint},
                                     {"car window", {0.6, 3.67, 1.25}, {0, -1, 0.28}, kCarWindow}};
  std::map<int, double> spread;
  for (const auto& p : probes) {
    const Vector3d n = p.n.normalized(), side = n.cross(Vector3d::UnitZ()).normalized();
    const Vector3d up = Eigen::AngleAxisd(0.52, side) * n, turned = Eigen::AngleAxisd(0.52, Vector3d::UnitZ()) * n;
    double lo = 1e9, hi = -1e9;
    for (const Vector3d& d : {n, up, turned}) {
      const data::Camera c = look_at(p.X + 3.0 * d, p.X, 32, 1200);
      const ViewRender v = r.render(c);
      ASSERT_EQ(v.material.at<std::uint8_t>(16, 16), p.material) << p.what;
      cv::Mat grey;
      cv::cvtColor(v.rgb(cv::Rect(13, 13, 6, 6)), grey, cv::COLOR_BGR2GRAY);
      const double m = cv::mean(grey)[0];
      lo = std::min(lo, m), hi = std::max(hi, m);
    }
    spread[p.material] = std::max(spread[p.material], hi - lo);
    std::printf("[view dependence] %-12s luma of the same point from 3 directions varies by %.1f levels\n", p.what,
                hi - lo);
  }
  EXPECT_LT(spread[kFacade], 3.0);
  EXPECT_LT(spread[kPillar], 3.0);
  EXPECT_GT(spread[kCarPaint], 10.0);
  EXPECT_GT(spread[kCarWindow], 10.0);
}

TEST(Render, GroundTruthHasNoNaNAndNormalsFaceTheCamera) {
  const Generated& g = fixture::small_scene();
  for (std::size_t v = 0; v < g.renders.size(); ++v) {
    const ViewRender& r = g.renders[v];
    const data::Camera& c = g.path[v].camera;
    const Vector3d C = c.centre();
    int surface = 0;
    for (int y = 0; y < r.depth.rows; ++y)
      for (int x = 0; x < r.depth.cols; ++x) {
        const float d = r.depth.at<float>(y, x);
        const cv::Vec3f n = r.normal.at<cv::Vec3f>(y, x);
        const int m = r.material.at<std::uint8_t>(y, x);
        ASSERT_TRUE(std::isfinite(d) && d >= 0) << "view " << v << " (" << x << "," << y << ")";
        ASSERT_TRUE(std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2]));
        ASSERT_LT(m, kMaterialCount);
        if (d == 0) {
          ASSERT_EQ(m, kNone);
          ASSERT_EQ(cv::norm(n), 0.0);
          continue;
        }
        ++surface;
        ASSERT_NE(m, kNone);
        ASSERT_NEAR(cv::norm(n), 1.0, 1e-3);
        const Vector3d X = unproject(c, {x + 0.5, y + 0.5}, d);
        ASSERT_GE(Vector3d(n[0], n[1], n[2]).dot(C - X), 0.0);
      }
    EXPECT_GT(surface, r.depth.rows * r.depth.cols / 2) << "view " << v << " is mostly sky";
  }
}

TEST(Render, ImageLargerThanTheGlAllowsIsAClearError) {
  const Generated& g = fixture::small_scene();
  Renderer r(g.model);
  data::Camera c = g.path[0].camera;
  c.width = r.gl_info().max_renderbuffer_size + 1;
  try {
    r.render(c);
    FAIL() << "expected GlError";
  } catch (const gl::GlError& e) {
    EXPECT_NE(std::string(e.what()).find("GL_MAX_RENDERBUFFER_SIZE"), std::string::npos) << e.what();
  }
}
