#include "ibrflow/scene_import/lens.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ibrflow::scene_import {

bool Lens::distorted() const {
  return kind != Kind::Pinhole && std::any_of(coeffs.begin(), coeffs.end(), [](double c) { return c != 0.0; });
}

cv::Matx33d Lens::K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }

namespace {

double coeff(const Lens& l, std::size_t i) { return i < l.coeffs.size() ? l.coeffs[i] : 0.0; }

cv::Mat coeff_mat(const Lens& l) {
  // OpenCV takes 4, 5, 8, 12 or 14 Brown coefficients and exactly 4 fisheye ones.
  std::size_t n = l.kind == Lens::Kind::Fisheye ? 4 : (l.coeffs.size() <= 4 ? 4 : l.coeffs.size() <= 5 ? 5 : 8);
  cv::Mat d(1, static_cast<int>(n), CV_64F);
  for (std::size_t i = 0; i < n; ++i) d.at<double>(0, static_cast<int>(i)) = coeff(l, i);
  return d;
}

}  // namespace

Eigen::Vector2d distort_normalised(const Lens& l, const Eigen::Vector2d& xn) {
  const double x = xn.x(), y = xn.y();
  switch (l.kind) {
    case Lens::Kind::Pinhole:
      return xn;
    case Lens::Kind::Brown: {
      const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
      const double num = 1 + coeff(l, 0) * r2 + coeff(l, 1) * r4 + coeff(l, 4) * r6;
      const double den = 1 + coeff(l, 5) * r2 + coeff(l, 6) * r4 + coeff(l, 7) * r6;
      const double radial = std::abs(den) > 1e-300 ? num / den : num;
      const double p1 = coeff(l, 2), p2 = coeff(l, 3);
      return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
    }
    case Lens::Kind::Fisheye: {
      const double r = std::sqrt(x * x + y * y);
      // On the axis the fisheye scale theta_d / r tends to 1.
      if (r < 1e-15) return xn;
      const double th = std::atan(r), t2 = th * th;
      const double thd = th * (1 + t2 * (coeff(l, 0) + t2 * (coeff(l, 1) + t2 * (coeff(l, 2) + t2 * coeff(l, 3)))));
      return xn * (thd / r);
    }
  }
  return xn;
}

Eigen::Vector2d distort_pixel(const Lens& l, const Eigen::Vector2d& xn) {
  const Eigen::Vector2d d = distort_normalised(l, xn);
  return {l.fx * d.x() + l.cx, l.fy * d.y() + l.cy};
}

UndistortStats undistort_pixels(const Lens& l, std::vector<Eigen::Vector2d>& px) {
  UndistortStats st;
  st.points = px.size();
  if (!l.distorted() || px.empty()) return st;
  cv::Mat src(static_cast<int>(px.size()), 1, CV_64FC2), dst;
  for (std::size_t i = 0; i < px.size(); ++i) src.at<cv::Vec2d>(static_cast<int>(i)) = {px[i].x(), px[i].y()};
  // OpenCV's default is 5 fixed-point iterations, far from the 1e-6 px the
  // scene's reprojection checks rely on.
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-10);
  const cv::Matx33d K = l.K();
  if (l.kind == Lens::Kind::Fisheye)
    cv::fisheye::undistortPoints(src, dst, K, coeff_mat(l), cv::noArray(), K, crit);
  else
    cv::undistortPoints(src, dst, K, coeff_mat(l), cv::noArray(), K, crit);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const cv::Vec2d u = dst.at<cv::Vec2d>(static_cast<int>(i));
    const Eigen::Vector2d und(u[0], u[1]);
    const Eigen::Vector2d xn((und.x() - l.cx) / l.fx, (und.y() - l.cy) / l.fy);
    const double res = (distort_pixel(l, xn) - px[i]).norm();
    if (!(res <= 1e-6)) ++st.inexact;  // also counts NaN
    if (std::isfinite(res)) st.max_residual_px = std::max(st.max_residual_px, res);
    px[i] = und;
  }
  return st;
}

UndistortMaps undistort_maps(const Lens& l) {
  UndistortMaps m;
  if (!l.distorted()) return m;
  // remap's pixel (i, j) is the centre of pixel i, which is i + 0.5 in our
  // coordinates: shift the principal point into OpenCV's convention.
  cv::Matx33d K = l.K();
  K(0, 2) -= 0.5;
  K(1, 2) -= 0.5;
  const cv::Size size(l.width, l.height);
  if (l.kind == Lens::Kind::Fisheye)
    cv::fisheye::initUndistortRectifyMap(K, coeff_mat(l), cv::Matx33d::eye(), K, size, CV_32FC1, m.map1, m.map2);
  else
    cv::initUndistortRectifyMap(K, coeff_mat(l), cv::Matx33d::eye(), K, size, CV_32FC1, m.map1, m.map2);
  return m;
}

cv::Mat undistort_image(const cv::Mat& image, const UndistortMaps& maps) {
  if (maps.map1.empty()) return image;
  cv::Mat out;
  cv::remap(image, out, maps.map1, maps.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace ibrflow::scene_import
