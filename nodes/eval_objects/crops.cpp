#include "crops.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ibrflow::eval_objects {

std::vector<cv::Point2f> projected_outline(const std::vector<Eigen::Vector3d>& vertices,
                                           const Eigen::Matrix4d& model_to_world, const data::Camera& cam) {
  std::vector<cv::Point2f> pts;
  for (const auto& v : vertices) {
    const Eigen::Vector3d X = model_to_world.topLeftCorner<3, 3>() * v + model_to_world.topRightCorner<3, 1>();
    Eigen::Vector2d px;
    if (cam.project(X, px) && std::abs(px.x()) < 1e6 && std::abs(px.y()) < 1e6)
      pts.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
  }
  std::vector<cv::Point2f> hull;
  if (pts.size() >= 3) cv::convexHull(pts, hull);
  return hull;
}

namespace {

cv::Mat fit_height(const cv::Mat& m, int height) {
  const int w = std::max(1, static_cast<int>(std::lround(m.cols * static_cast<double>(height) / m.rows)));
  cv::Mat out;
  cv::resize(m, out, {w, height}, 0, 0, m.rows > height ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

cv::Rect2d scaled(const data::Box& b, const cv::Point2d& origin, double f) {
  return {(b.x0 - origin.x) * f, (b.y0 - origin.y) * f, b.width() * f, b.height() * f};
}

}  // namespace

cv::Mat car_crop(const cv::Mat& photo, const data::Box& true_box, const std::optional<data::Box>& detected,
                 const cv::Mat& render, const std::vector<cv::Point2f>& outline, int height) {
  data::Box u = true_box;
  if (detected && !detected->empty()) {
    u = u.empty() ? *detected
                  : data::Box{std::min(u.x0, detected->x0), std::min(u.y0, detected->y0), std::max(u.x1, detected->x1),
                              std::max(u.y1, detected->y1)};
  }
  if (u.empty() || photo.empty() || height <= 0) return {};
  // Context around the car, so a box that is too small or too large shows.
  const double pad = 0.2 * std::max(u.width(), u.height()) + 4.0;
  const data::Box c = data::clip({u.x0 - pad, u.y0 - pad, u.x1 + pad, u.y1 + pad}, photo.cols, photo.rows);
  const cv::Rect r(cv::Point(static_cast<int>(std::floor(c.x0)), static_cast<int>(std::floor(c.y0))),
                   cv::Point(static_cast<int>(std::ceil(c.x1)), static_cast<int>(std::ceil(c.y1))));
  if (r.width <= 0 || r.height <= 0) return {};
  const cv::Mat base = fit_height(photo(r), height);
  const double f = static_cast<double>(height) / r.height;
  const cv::Point2d o(r.x, r.y);
  cv::Mat boxes = base.clone();
  cv::rectangle(boxes, scaled(true_box, o, f), cv::Scalar(255, 255, 255), 1);
  if (detected) cv::rectangle(boxes, scaled(*detected, o, f), cv::Scalar(0, 200, 0), 2);
  cv::Mat model =
      render.empty() ? cv::Mat(height, height, CV_8UC3, cv::Scalar(128, 128, 128)) : fit_height(render, height);
  cv::Mat posed = base.clone();
  if (!outline.empty()) {
    std::vector<cv::Point> p;
    for (const auto& q : outline)
      p.emplace_back(static_cast<int>(std::lround((q.x - o.x) * f)), static_cast<int>(std::lround((q.y - o.y) * f)));
    cv::polylines(posed, p, true, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  }
  const cv::Mat gap(height, 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{boxes, gap, model, gap, posed}, out);
  return out;
}

}  // namespace ibrflow::eval_objects
