// A street mesh written as OBJ + MTL + PNG (TORCS layout: Y up) for tests
// that place cars with ibr.scene.assets: a 40 x 20 m ground and one wall
// facing the cameras, both under one texture (metres / 4 per repeat).
// Callers link OpenCV's imgcodecs and imgproc.
#pragma once

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <filesystem>
#include <fstream>

namespace ibrflow::test {

struct StreetObj {
  double wall_y = 9;    // the wall's plane, world y (Z up)
  unsigned seed = 13;   // of the texture
  bool smooth = false;  // smooth noise under thin joints (plaster, paving); else blocky noise
};

inline std::filesystem::path write_street_obj(const std::filesystem::path& dir, const StreetObj& s = {}) {
  cv::Mat small(s.smooth ? 16 : 24, s.smooth ? 16 : 24, CV_8UC3), big;
  cv::RNG rng(s.seed);
  rng.fill(small, cv::RNG::UNIFORM, s.smooth ? 70 : 60, s.smooth ? 190 : 200);
  cv::resize(small, big, {256, 256}, 0, 0, s.smooth ? cv::INTER_CUBIC : cv::INTER_NEAREST);
  if (s.smooth)
    for (int k = 0; k < 256; k += 32) {
      cv::line(big, {k, 0}, {k, 255}, cv::Scalar(60, 60, 60), 1);
      cv::line(big, {0, k}, {255, k}, cv::Scalar(60, 60, 60), 1);
    }
  cv::imwrite((dir / "tex.png").string(), big);
  std::ofstream m(dir / "street.mtl");
  m << "newmtl street\nKd 1 1 1\nmap_Kd tex.png\n";
  std::ofstream o(dir / "street.obj");
  o << "mtllib street.mtl\nusemtl street\n";
  int n = 0;
  const auto quad = [&](std::array<std::array<double, 3>, 4> p, bool ground) {
    for (const auto& q : p) {
      o << "v " << q[0] << ' ' << q[2] << ' ' << -q[1] << '\n';
      o << "vt " << q[0] / 4 << ' ' << (ground ? q[1] : q[2]) / 4 << '\n';
    }
    o << "f " << n + 1 << '/' << n + 1 << ' ' << n + 2 << '/' << n + 2 << ' ' << n + 3 << '/' << n + 3 << ' ' << n + 4
      << '/' << n + 4 << '\n';
    n += 4;
  };
  quad({{{-20, -8, 0}, {20, -8, 0}, {20, 12, 0}, {-20, 12, 0}}}, true);
  quad({{{-20, s.wall_y, 0}, {20, s.wall_y, 0}, {20, s.wall_y, 7}, {-20, s.wall_y, 7}}}, false);
  return dir / "street.obj";
}

}  // namespace ibrflow::test
