// Constructed cameras and superpixels whose samples lie exactly on a known
// plane, so every method's answer is known in closed form.
#pragma once

#include "ibrflow/warp/superpixel_warp.h"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>
#include <random>

namespace warp_test {

using namespace ibrflow;
using namespace ibrflow::warp;

inline Eigen::Matrix3d rotation(const Eigen::Vector3d& axis, double deg) {
  return Eigen::AngleAxisd(deg * std::numbers::pi / 180.0, axis.normalized()).toRotationMatrix();
}

inline data::Camera camera(const std::string& name, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  data::Camera c;
  c.name = name;
  c.width = 160;
  c.height = 120;
  c.fx = 150;
  c.fy = 152;
  c.cx = 80;
  c.cy = 60;
  c.R = R;
  c.t = t;
  return c;
}

// A source camera that is not at the world origin, so relative poses matter.
inline data::Camera source_camera() { return camera("src", rotation({0, 1, 0}, 10), {0.1, -0.2, 0.3}); }

// A target moved and turned a little relative to the source (camera space
// of the source: 0.4 to the right, 0.1 down, 0.2 closer).
inline data::Camera target_camera(const data::Camera& s) {
  const Eigen::Matrix3d Rrel = rotation({0, 1, 0}, -4) * rotation({1, 0, 0}, 2);
  const Eigen::Vector3d trel(-0.4, -0.1, -0.2);
  return camera("dst", Rrel * s.R, Rrel * s.t + trel);
}

// A target that only moves (no turn): a fronto-parallel plane then maps by
// a similarity (scale about the principal point plus a shift).
inline data::Camera translated_target(const data::Camera& s) {
  return camera("dst", s.R, s.t + Eigen::Vector3d(-0.4, -0.1, -0.2));
}

struct TruePlane {
  Eigen::Vector3d n;  // unit, source camera coordinates
  double d;
};

// The plane through the point at `depth` on the ray through `px`, with a
// normal tilted from the optical axis by `tilt_deg` about `axis`.
inline TruePlane plane_through(const data::Camera& c, const Eigen::Vector2d& px, double depth, double tilt_deg,
                               const Eigen::Vector3d& axis = {0, 1, 0}) {
  const Eigen::Vector3d n = rotation(axis, tilt_deg) * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d X = depth * Eigen::Vector3d((px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy, 1.0);
  return {n, -n.dot(X)};
}

inline double plane_depth(const data::Camera& c, const TruePlane& p, const Eigen::Vector2d& px) {
  const Eigen::Vector3d ray((px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy, 1.0);
  return -p.d / p.n.dot(ray);
}

// Where a source pixel on the plane lands in the target (pixel, depth).
inline Eigen::Vector3d true_map(const data::Camera& s, const data::Camera& t, const TruePlane& p,
                                const Eigen::Vector2d& px) {
  const double z = plane_depth(s, p, px);
  const Eigen::Vector3d Xs = z * Eigen::Vector3d((px.x() - s.cx) / s.fx, (px.y() - s.cy) / s.fy, 1);
  const Eigen::Vector3d Xw = s.R.transpose() * (Xs - s.t);
  const Eigen::Vector3d Xt = t.to_camera(Xw);
  const Eigen::Vector2d q = t.project_camera(Xt);
  return {q.x(), q.y(), Xt.z()};
}

// A superpixel over `bbox` with `per_side`^2 jittered samples on the plane,
// its plane row (kPlaneValid | kFrontoValid) and median depth.
inline SuperpixelGeometry plane_superpixel(const data::Camera& c, const cv::Rect& bbox, const TruePlane& p,
                                           int per_side, unsigned seed = 1) {
  SuperpixelGeometry g;
  g.bbox = bbox;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<double> depths;
  for (int i = 0; i < per_side; ++i)
    for (int j = 0; j < per_side; ++j) {
      data::DepthSample s;
      const double fx = (j + 0.5) / per_side, fy = (i + 0.5) / per_side;
      s.xy = {bbox.x + fx * bbox.width + jitter(rng) * bbox.width / per_side,
              bbox.y + fy * bbox.height + jitter(rng) * bbox.height / per_side};
      s.depth = plane_depth(c, p, s.xy);
      g.samples.push_back(s);
      depths.push_back(s.depth);
    }
  g.real_samples = static_cast<int>(g.samples.size());
  std::sort(depths.begin(), depths.end());
  g.plane.n = p.n;
  g.plane.d = p.d;
  g.plane.median_depth = depths.empty() ? 0.0 : depths[depths.size() / 2];
  g.plane.flags = data::kPlaneValid | data::kFrontoValid;
  g.plane.inliers = static_cast<int>(g.samples.size());
  return g;
}

inline SourceView one_superpixel_view(const data::Camera& c, SuperpixelGeometry g) {
  SourceView v;
  v.camera = c;
  v.superpixels.push_back(std::move(g));
  return v;
}

inline bool finite(const Patch& p) {
  for (const PatchVertex& v : p.vertices)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(v.target[static_cast<std::size_t>(k)]) ||
          !std::isfinite(v.source[static_cast<std::size_t>(k)]))
        return false;
  return true;
}

}  // namespace warp_test
