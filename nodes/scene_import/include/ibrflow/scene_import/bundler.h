// A Bundler v0.3 reconstruction (bundle.out + list.txt) as the files hold it.
//
// Bundler's conventions, unlike ours: the camera looks down -Z with +Y up
// (x_c = R x_w + t, projection p = -x_c / z_c); image coordinates are
// relative to the image centre with +y up; one focal f and radial distortion
// r(p) = 1 + k1 |p|^2 + k2 |p|^4 applied to the normalised p. A camera with
// f = 0 was not reconstructed.
#pragma once

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::scene_import {

struct BundlerCamera {
  double f = 0, k1 = 0, k2 = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::size_t line = 0;  // of f k1 k2 in bundle.out
};

struct BundlerView {
  int camera = 0;
  int key = 0;          // feature index in the image, kept only for writing back
  double x = 0, y = 0;  // centre-relative pixels, +y up
};

struct BundlerPoint {
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  std::vector<BundlerView> views;
  std::size_t line = 0;  // of the position line
};

struct BundlerModel {
  std::vector<BundlerCamera> cameras;
  std::vector<BundlerPoint> points;
  std::vector<std::string> images;               // list.txt: one path per camera, relative to its folder
  std::filesystem::path bundle_file, list_file;  // set by the reader, for messages
};

// Reads bundle.out and list.txt (empty path: look beside bundle.out, then
// one folder up). Throws data::DataError naming the file and line.
BundlerModel read_bundler(const std::filesystem::path& bundle_out, const std::filesystem::path& list_txt = {});
// Writes `dir`/bundle.out and `dir`/list.txt atomically.
void write_bundler(const BundlerModel& m, const std::filesystem::path& dir);

}  // namespace ibrflow::scene_import
