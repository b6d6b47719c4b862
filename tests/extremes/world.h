// Constructed scenes for the extremes suite: textured planes seen by pinhole
// cameras (R = I, looking down +Z), rendered exactly by ray casting, with
// sparse points sampled on the surfaces and tracks wherever a point is the
// nearest surface of a view. Each degenerate case is a variation of one
// WorldSpec, so a failure points at the one thing that changed.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::extremes {

// n.X + d = 0 in the world frame.
struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d(0, 0, 1);
  double d = -3;
};

// A wall at Z = z, or one through (0, 0, z) turned by `deg` about +Y.
inline Plane wall(double z, double deg = 0) {
  const double a = deg * std::numbers::pi / 180;
  const Eigen::Vector3d n(std::sin(a), 0, std::cos(a));
  return {n, -z * n.z()};
}

enum class Points { Spread, OneSpot, None };

struct WorldSpec {
  int width = 64, height = 48;
  double focal = 56;
  std::vector<Eigen::Vector3d> centres = {{0, 0, 0}, {0.25, 0, 0}, {0.5, 0, 0}, {0.75, 0, 0}};
  std::vector<Eigen::Vector3d> novel = {{0.4, 0.05, 0.2}};
  bool novel_faces_away = false;  // novel cameras turned 180 deg about +Y
  std::vector<Plane> planes = {wall(3)};
  Points points = Points::Spread;
  int point_step = 3;                                // px between point samples in view 0
  bool flat = false;                                 // every surface one colour
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // added to every world coordinate
};

inline data::Camera camera(const std::string& name, const Eigen::Vector3d& c, const WorldSpec& w,
                           bool faces_away = false) {
  data::Camera cam;
  cam.name = cam.image = name;
  cam.width = w.width, cam.height = w.height;
  cam.fx = cam.fy = w.focal;
  cam.cx = w.width / 2.0, cam.cy = w.height / 2.0;
  if (faces_away) cam.R = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  cam.t = -cam.R * (c + w.offset);
  return cam;
}

// Busy but smooth colour on world points (in the un-offset frame).
inline cv::Vec3b texture(const Eigen::Vector3d& X, bool flat) {
  if (flat) return {90, 140, 200};
  const double k = 2 * std::numbers::pi;
  auto ch = [&](double a, double b, double c) {
    const double v =
        128 + 55 * std::sin(k * (X.x() / a + X.z() / (1.7 * a))) + 45 * std::sin(k * (X.y() / b + 0.3 * X.x() / b) + c);
    return static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
  };
  return {ch(0.23, 0.19, 0.5), ch(0.31, 0.17, 1.7), ch(0.19, 0.29, 2.9)};
}

// Nearest world point (un-offset frame) on the ray through pixel (x, y).
inline std::optional<Eigen::Vector3d> hit(const data::Camera& c, const WorldSpec& w, double x, double y) {
  const Eigen::Vector3d o = c.centre() - w.offset;
  const Eigen::Vector3d r = c.R.transpose() * Eigen::Vector3d((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1);
  double best = std::numeric_limits<double>::infinity();
  for (const Plane& p : w.planes) {
    const double den = p.n.dot(r);
    if (std::abs(den) < 1e-12) continue;
    const double s = -(p.n.dot(o) + p.d) / den;
    if (s > 1e-6 && s < best) best = s;
  }
  if (!std::isfinite(best)) return std::nullopt;
  return o + best * r;
}

inline cv::Mat render(const data::Camera& c, const WorldSpec& w) {
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      if (const auto X = hit(c, w, x + 0.5, y + 0.5)) img.at<cv::Vec3b>(y, x) = texture(*X, w.flat);
  return img;
}

// Observations of X in every view where it is the nearest surface.
inline std::vector<data::Observation> track(const Eigen::Vector3d& X, const std::vector<data::Camera>& cams,
                                            const WorldSpec& w) {
  std::vector<data::Observation> t;
  for (std::size_t v = 0; v < cams.size(); ++v) {
    Eigen::Vector2d px;
    if (!cams[v].project(X + w.offset, px)) continue;
    if (px.x() < 0 || px.y() < 0 || px.x() >= cams[v].width || px.y() >= cams[v].height) continue;
    const auto near = hit(cams[v], w, px.x(), px.y());
    if (!near || (*near - X).norm() > 1e-6 * (1 + X.norm())) continue;
    t.push_back({static_cast<int>(v), px});
  }
  return t;
}

// Points sampled on view 0's pixel grid (or a 3x3 px spot at its centre).
inline std::vector<data::ScenePoint> sample_points(const std::vector<data::Camera>& cams, const WorldSpec& w) {
  std::vector<data::ScenePoint> pts;
  if (w.points == Points::None || cams.empty()) return pts;
  const data::Camera& c = cams[0];
  const bool spot = w.points == Points::OneSpot;
  const int x0 = spot ? c.width / 2 - 1 : 0, x1 = spot ? c.width / 2 + 2 : c.width;
  const int y0 = spot ? c.height / 2 - 1 : 0, y1 = spot ? c.height / 2 + 2 : c.height;
  const int step = spot ? 1 : w.point_step;
  for (int y = y0; y < y1; y += step)
    for (int x = x0; x < x1; x += step) {
      const auto X = hit(c, w, x + 0.5, y + 0.5);
      if (!X) continue;
      data::ScenePoint p;
      p.X = *X + w.offset;
      p.rgb = {128, 128, 128};
      p.track = track(*X, cams, w);
      if (p.track.size() >= 2 || cams.size() == 1) pts.push_back(std::move(p));
    }
  return pts;
}

struct Built {
  data::Scene scene;  // training views with points
  std::vector<cv::Mat> images;
  data::Scene novel;  // cameras to render, with their true images
  std::vector<cv::Mat> novel_images;
};

inline Built build(const WorldSpec& w) {
  Built b;
  b.scene.format = b.novel.format = "synthetic";
  b.scene.source = b.novel.source = "extremes test world";
  for (std::size_t i = 0; i < w.centres.size(); ++i)
    b.scene.cameras.push_back(camera("view_" + std::to_string(i), w.centres[i], w));
  for (std::size_t i = 0; i < w.novel.size(); ++i)
    b.novel.cameras.push_back(camera("novel_" + std::to_string(i), w.novel[i], w, w.novel_faces_away));
  b.scene.points = sample_points(b.scene.cameras, w);
  for (const auto& c : b.scene.cameras) b.images.push_back(render(c, w));
  for (const auto& c : b.novel.cameras) b.novel_images.push_back(render(c, w));
  return b;
}

}  // namespace ibrflow::extremes
