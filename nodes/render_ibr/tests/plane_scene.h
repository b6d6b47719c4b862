// Constructed scenes for the renderer tests: one textured plane in the world,
// pinhole cameras looking at it, images ray-cast on the CPU (the ground
// truth for any camera), square-grid superpixels with exact depth samples and
// exact planes.
#pragma once

#include "ibrflow_test/grid_view.h"
#include "ibrflow/render_ibr/renderer.h"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::test {

struct PlaneWorld {
  Eigen::Vector3d n = Eigen::Vector3d(0, 0, -1);  // unit, world; n.X + d = 0
  double d = 4;
  Eigen::Vector3d origin = Eigen::Vector3d(0, 0, 4);
  Eigen::Vector3d u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();  // texture axes
};

// The wall z = 4 facing cameras at z = 0.
inline PlaneWorld fronto_wall() { return {}; }

// A plane through (0, 0, 4) turned by `deg` about the vertical (Y) axis.
inline PlaneWorld slanted_plane(double deg) {
  PlaneWorld w;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()).matrix();
  w.n = r * Eigen::Vector3d(0, 0, -1);
  w.u = r * Eigen::Vector3d::UnitX();
  w.d = -w.n.dot(w.origin);
  return w;
}

// Smooth texture in linear RGB (periods of 12-20 px at the test sizes), so
// bilinear sampling is close to point sampling.
inline Eigen::Vector3d texture_at(const PlaneWorld& w, const Eigen::Vector3d& X) {
  const double a = (X - w.origin).dot(w.u), b = (X - w.origin).dot(w.v);
  constexpr double tau = 2 * M_PI;
  return {0.45 + 0.35 * std::sin(tau * a / 0.7), 0.45 + 0.35 * std::sin(tau * b / 0.55),
          0.4 + 0.3 * std::sin(tau * (a + 0.6 * b) / 0.9)};
}

inline std::uint8_t srgb8(double c) {
  c = std::clamp(c, 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(255 * s));
}

// Camera at `centre` looking along world +Z turned by `yaw_deg` about Y.
inline data::Camera camera_at(const std::string& name, const Eigen::Vector3d& centre, double yaw_deg = 0,
                              int width = 96, int height = 64, double f = 90) {
  data::Camera c;
  c.name = name;
  c.width = width;
  c.height = height;
  c.fx = c.fy = f;
  c.cx = width / 2.0;
  c.cy = height / 2.0;
  const Eigen::Matrix3d c2w = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY()).matrix();
  c.R = c2w.transpose();
  c.t = -c.R * centre;
  return c;
}

// Camera Z of the plane through pixel (x, y), nullopt when it misses.
inline std::optional<double> plane_depth(const data::Camera& c, const PlaneWorld& w, double x, double y) {
  const Eigen::Vector3d r((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1);  // camera ray, z = 1
  const Eigen::Vector3d rw = c.R.transpose() * r;
  const double den = w.n.dot(rw);
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double z = -(w.n.dot(c.centre()) + w.d) / den;
  if (!(z > 0)) return std::nullopt;
  return z;
}

inline cv::Mat ray_cast(const data::Camera& c, const PlaneWorld& w) {
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const auto z = plane_depth(c, w, x + 0.5, y + 0.5);
      if (!z) continue;
      const Eigen::Vector3d xc((x + 0.5 - c.cx) / c.fx * *z, (y + 0.5 - c.cy) / c.fy * *z, *z);
      const Eigen::Vector3d col = texture_at(w, c.R.transpose() * (xc - c.t));
      img.at<cv::Vec3b>(y, x) = {srgb8(col.z()), srgb8(col.y()), srgb8(col.x())};
    }
  return img;
}

// A source view of the plane: `cell` px square superpixels, a 3 x 3 grid of
// exact samples in each, the exact plane (camera coordinates, n away from
// the camera) and the median sample depth.
inline render_ibr::SourceInput make_source(const data::Camera& c, const PlaneWorld& w, int cell = 16) {
  const data::SuperpixelView seg = grid_view(c.width / cell, c.height / cell, cell, cell, c.name);
  data::DepthSampleView samples{c.name, {}, static_cast<int>(seg.superpixels.size())};
  data::PlaneView planes{c.name, {}};
  Eigen::Vector3d nc = c.R * w.n;
  double dc = w.d - nc.dot(c.t);
  if (dc > 0) {
    nc = -nc;
    dc = -dc;
  }
  for (const auto& sp : seg.superpixels) {
    std::vector<double> depths;
    for (int k = 0; k < 9; ++k) {
      data::DepthSample s;
      s.superpixel = sp.id;
      s.xy = {sp.bbox.x + (0.5 + 2 * (k % 3)) * sp.bbox.width / 6.0,
              sp.bbox.y + (0.5 + 2 * (k / 3)) * sp.bbox.height / 6.0};
      const auto z = plane_depth(c, w, s.xy.x(), s.xy.y());
      if (!z) continue;
      s.depth = *z;
      depths.push_back(*z);
      samples.samples.push_back(s);
    }
    data::SuperpixelPlane p;
    if (!depths.empty()) {
      std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
      p.median_depth = depths[depths.size() / 2];
      p.n = nc;
      p.d = dc;
      p.inliers = static_cast<int>(depths.size());
      p.flags = data::kPlaneValid | data::kFrontoValid;
    }
    planes.planes.push_back(p);
  }
  render_ibr::SourceInput in;
  in.image = ray_cast(c, w);
  in.superpixels = seg.labels;
  in.view = warp::make_source_view(c, seg, samples, planes);
  return in;
}

// Every superpixel labelled `label` with probability `p`.
inline void label_all(render_ibr::SourceInput& s, int label, double p = 1.0) {
  s.labels.assign(s.view.superpixels.size(), data::SuperpixelLabel{});
  for (auto& l : s.labels) {
    l.label = label;
    l.probability = p;
  }
}

inline double psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = {}) {
  double se = 0;
  long n = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) {
      if (!mask.empty() && !mask.at<std::uint8_t>(y, x)) continue;
      for (int k = 0; k < 3; ++k) {
        const double d = a.at<cv::Vec3b>(y, x)[k] - b.at<cv::Vec3b>(y, x)[k];
        se += d * d;
      }
      n += 3;
    }
  if (n == 0) return 0;
  const double mse = se / static_cast<double>(n);
  return mse <= 0 ? 99 : 10 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace ibrflow::test
