// Textured planes seen by pinhole cameras, rendered exactly: each pixel's
// ray meets the plane; the texture is smooth noise in the plane's own
// coordinates. Known depth and normal at every pixel, for the stereo and
// fusion tests.
#pragma once

#include "ibrflow/mvs/patchmatch.h"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace ibrflow::test {

using Eigen::Vector3d;

inline constexpr int kW = 160, kH = 120;

inline data::Camera camera_at(const Vector3d& centre, const std::string& name, double yaw_deg = 0) {
  data::Camera c;
  c.name = name;
  c.width = kW;
  c.height = kH;
  c.fx = c.fy = 150;
  c.cx = kW / 2.0;
  c.cy = kH / 2.0;
  c.R = Eigen::AngleAxisd(yaw_deg * M_PI / 180, Vector3d::UnitY()).toRotationMatrix().transpose();
  c.t = -c.R * centre;
  return c;
}

// A plane through `p0` with unit normal `n`, textured by smooth noise; a
// disc of constant grey around `flat_centre` (radius flat_r, plane units)
// when flat_r > 0.
struct Plane {
  Vector3d p0{0, 0, 5}, n{0, 0, -1};
  Vector3d flat_centre{0, 0, 5};
  double flat_r = 0;
  cv::Mat texture;  // CV_32F, 1 texel = 2.5 cm: about a pixel at 5 m, band-limited by the blur

  Plane() {
    cv::RNG rng(7);
    texture = cv::Mat(600, 600, CV_32F);
    rng.fill(texture, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(texture, texture, {0, 0}, 1.5);
    cv::normalize(texture, texture, 0.1, 0.9, cv::NORM_MINMAX);
  }
  // The plane's own axes.
  void axes(Vector3d& u, Vector3d& v) const {
    u = n.cross(Vector3d::UnitY()).normalized();
    v = n.cross(u).normalized();
  }
  float texel(double tu, double tv) const {
    const int x0 = std::clamp(static_cast<int>(std::floor(tu)), 0, texture.cols - 2);
    const int y0 = std::clamp(static_cast<int>(std::floor(tv)), 0, texture.rows - 2);
    const float fx = static_cast<float>(std::clamp(tu - x0, 0.0, 1.0)),
                fy = static_cast<float>(std::clamp(tv - y0, 0.0, 1.0));
    return (1 - fy) * ((1 - fx) * texture.at<float>(y0, x0) + fx * texture.at<float>(y0, x0 + 1)) +
           fy * ((1 - fx) * texture.at<float>(y0 + 1, x0) + fx * texture.at<float>(y0 + 1, x0 + 1));
  }
  // The plane point on the ray through pixel coordinates (u, v).
  Vector3d hit(const data::Camera& c, double u, double v) const {
    const Vector3d C = c.centre(), dir = c.R.transpose() * (c.K().inverse() * Vector3d(u, v, 1));
    return C + (n.dot(p0 - C) / n.dot(dir)) * dir;
  }
  // 4 x 4 samples per pixel, so far, foreshortened texture does not alias
  // differently in each view.
  mvs::StereoView render(const data::Camera& c, cv::Mat* depth = nullptr) const {
    mvs::StereoView view{cv::Mat(c.height, c.width, CV_32F, cv::Scalar(0)), c};
    if (depth) *depth = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(0));
    Vector3d u, v;
    axes(u, v);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        double g = 0;
        for (int sy = 0; sy < 4; ++sy)
          for (int sx = 0; sx < 4; ++sx) {
            const Vector3d X = hit(c, x + (sx + 0.5) / 4, y + (sy + 0.5) / 4);
            const bool flat = flat_r > 0 && (X - flat_centre).norm() <= flat_r;
            g += flat ? 0.5 : texel((X - p0).dot(u) * 40 + 300, (X - p0).dot(v) * 40 + 300);
          }
        view.grey.at<float>(y, x) = static_cast<float>(g / 16);
        if (depth) depth->at<float>(y, x) = static_cast<float>(c.to_camera(hit(c, x + 0.5, y + 0.5)).z());
      }
    return view;
  }
};

}  // namespace ibrflow::test
