#include "ibrflow/scene_import/topview.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ibrflow::scene_import {

namespace {

Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& u) {
  const Eigen::Vector3d a = std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (a - a.dot(u) * u).normalized();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

cv::Point to_cv(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y()))};
}

}  // namespace

Eigen::Vector2d TopView::pixel(const Eigen::Vector3d& X) const {
  return {(X.dot(right) - a0) * scale, (b0 - X.dot(forward)) * scale};
}

TopView draw_topview(const data::Scene& s, int size) {
  size = std::clamp(size, 16, 16384);
  TopView v;
  Eigen::Vector3d up = Eigen::Vector3d::Zero(), fwd = Eigen::Vector3d::Zero();
  for (const auto& c : s.cameras) {
    up += -c.R.row(1).transpose();  // image -Y is the camera's up
    fwd += c.R.row(2).transpose();
  }
  v.up = up.norm() > 1e-9 ? Eigen::Vector3d(up.normalized()) : Eigen::Vector3d(0, -1, 0);
  fwd -= fwd.dot(v.up) * v.up;
  // Cameras all looking straight down (or opposite ways) leave no mean
  // heading: any direction in the ground plane will do.
  v.forward = fwd.norm() > 1e-9 ? Eigen::Vector3d(fwd.normalized()) : any_perpendicular(v.up);
  // Seen from above, forward up the picture and right = forward x up keep it unmirrored.
  v.right = v.forward.cross(v.up);

  std::vector<double> pa, pb;
  for (const auto& p : s.points) pa.push_back(p.X.dot(v.right)), pb.push_back(p.X.dot(v.forward));
  double amin = quantile(pa, 0.02), amax = quantile(pa, 0.98), bmin = quantile(pb, 0.02), bmax = quantile(pb, 0.98);
  if (pa.empty()) {
    const Eigen::Vector3d c0 = s.cameras.empty() ? Eigen::Vector3d::Zero() : s.cameras[0].centre();
    amin = amax = c0.dot(v.right);
    bmin = bmax = c0.dot(v.forward);
  }
  for (const auto& c : s.cameras) {
    const Eigen::Vector3d C = c.centre();
    amin = std::min(amin, C.dot(v.right)), amax = std::max(amax, C.dot(v.right));
    bmin = std::min(bmin, C.dot(v.forward)), bmax = std::max(bmax, C.dot(v.forward));
  }
  double wa = amax - amin, wb = bmax - bmin;
  const double ext = std::max({wa, wb, 1e-12});
  // A scene that is a line or a point still gets a square of some size.
  wa = std::max(wa, 0.05 * ext), wb = std::max(wb, 0.05 * ext);
  const double margin = 0.06;
  amin -= margin * wa, amax += margin * wa, bmin -= margin * wb, bmax += margin * wb;
  wa = amax - amin, wb = bmax - bmin;
  const int W = wa >= wb ? size : std::max(16, static_cast<int>(std::lround(size * wa / wb)));
  const int H = wa >= wb ? std::max(16, static_cast<int>(std::lround(size * wb / wa))) : size;
  v.scale = std::min(W / wa, H / wb);
  v.a0 = amin;
  v.b0 = bmax;
  v.image = cv::Mat(H, W, CV_8UC3, cv::Scalar(30, 30, 30));

  const int dot = std::max(1, size / 700);  // a single pixel vanishes in a big picture
  // Highest points last: from above, they hide what is under them.
  std::vector<std::size_t> order(s.points.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return s.points[a].X.dot(v.up) < s.points[b].X.dot(v.up); });
  for (std::size_t i : order) {
    const auto& p = s.points[i];
    const cv::Point q = to_cv(v.pixel(p.X));
    if (q.x < 0 || q.y < 0 || q.x >= W || q.y >= H) continue;
    const cv::Vec3b bgr(p.rgb[2], p.rgb[1], p.rgb[0]);
    if (dot > 1)
      cv::rectangle(v.image, cv::Rect(q.x, q.y, dot, dot), cv::Scalar(bgr[0], bgr[1], bgr[2]), cv::FILLED);
    else
      v.image.at<cv::Vec3b>(q) = bgr;
  }

  const double wedge = 0.05 * size;
  const int thick = std::max(1, size / 600);
  const cv::Scalar cam_colour(40, 200, 255), ray_colour(40, 120, 255);
  for (const auto& c : s.cameras) {
    const Eigen::Vector2d o = v.pixel(c.centre());
    const Eigen::Vector3d d3 = c.R.row(2).transpose();
    Eigen::Vector2d d(d3.dot(v.right), -d3.dot(v.forward));  // picture y grows downwards
    if (d.norm() > 1e-6) {
      d.normalize();
      const double half = c.fx > 0 && c.width > 0 ? std::atan(0.5 * c.width / c.fx) : 0.5;
      // A frustum triangle: apex at the camera, far edge across its view.
      const cv::Point a = to_cv(o + wedge * (Eigen::Rotation2Dd(-half) * d));
      const cv::Point b = to_cv(o + wedge * (Eigen::Rotation2Dd(half) * d));
      cv::line(v.image, to_cv(o), a, cam_colour, thick, cv::LINE_AA);
      cv::line(v.image, to_cv(o), b, cam_colour, thick, cv::LINE_AA);
      cv::line(v.image, a, b, cam_colour, thick, cv::LINE_AA);
      cv::line(v.image, to_cv(o), to_cv(o + 1.3 * wedge * d), ray_colour, thick, cv::LINE_AA);
    }
    cv::circle(v.image, to_cv(o), std::max(2, size / 300), cam_colour, cv::FILLED, cv::LINE_AA);
  }
  return v;
}

}  // namespace ibrflow::scene_import
