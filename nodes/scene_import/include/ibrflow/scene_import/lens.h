// A camera before undistortion: pinhole intrinsics plus lens distortion in
// OpenCV's terms, and the undistortion of points and images to the pinhole
// camera with the same K and size.
//
// Pixel convention: every pixel coordinate here, in and out, has pixel
// centres at integer + 0.5 (COLMAP's and ours). cv::undistortPoints only ever
// uses u - cx, so it needs no shift; cv::remap addresses pixel centres at
// integers, so undistort_image() hands OpenCV cx - 0.5, cy - 0.5.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ibrflow::scene_import {

struct Lens {
  enum class Kind {
    Pinhole,
    Brown,    // OpenCV's radial-tangential (+ rational): k1 k2 p1 p2 [k3 [k4 k5 k6]]
    Fisheye,  // OpenCV's fisheye (equidistant + polynomial): k1 k2 k3 k4
  };
  std::string model;  // the source's model name, for reports ("SIMPLE_RADIAL")
  int width = 0, height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;
  Kind kind = Kind::Pinhole;
  std::vector<double> coeffs;
  std::string where;  // the record that defined it, for messages

  bool distorted() const;  // some coefficient is nonzero
  cv::Matx33d K() const;
};

// Forward model on normalised coordinates ((u - cx) / fx, ...); for checks
// and for writing synthetic distorted data.
Eigen::Vector2d distort_normalised(const Lens& lens, const Eigen::Vector2d& xn);
// Pixel of a camera-space direction as the distorted camera sees it.
Eigen::Vector2d distort_pixel(const Lens& lens, const Eigen::Vector2d& xn);

struct UndistortStats {
  std::size_t points = 0;
  std::size_t inexact = 0;  // redistorted more than 1e-6 px from the input
  double max_residual_px = 0;
};
// Distorted pixels -> pinhole pixels of the same K, in place. The inversion
// is iterated to 1e-10 px, then checked by distorting again.
UndistortStats undistort_pixels(const Lens& lens, std::vector<Eigen::Vector2d>& px);

// Remap tables of one lens, reused for every image it took.
struct UndistortMaps {
  cv::Mat map1, map2;
};
UndistortMaps undistort_maps(const Lens& lens);
// Bilinear, black outside the source; any cv type remap supports.
cv::Mat undistort_image(const cv::Mat& image, const UndistortMaps& maps);

}  // namespace ibrflow::scene_import
