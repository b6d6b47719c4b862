// A Darknet YOLO small enough to write by hand, with a known answer, so the
// tests need no downloaded model.
//
// 32x32 input, then
//   conv 1x1 3->3, batch norm, linear: identity weights, BN scale 2, mean
//     0.5, variance 4, bias 0, so y = x - 0.5 (a misread BN order changes the
//     scores; the next layer's weights sum to zero, so the offset does not);
//   conv 1x1 3->7, linear, on the RGB channels:
//     tx = logit(0.25), ty = logit(0.75), tw = ln 1.5, th = ln 0.5,
//     objectness = 20 (R + B) - 40 G - 10, car = 20 (R - B) - 10,
//     person = 20 (B - R) - 10;
//   maxpool 8 / stride 8: a 4x4 grid of 8-px cells;
//   [yolo]: one 8x8 anchor, classes car and person.
// So a red (blue) patch alone in grid cell (i, j) gives one car (person) box
// centred at (8 i + 2, 8 j + 6) input px, 12 x 4 px, scored
// sigmoid(20 r - 10)^2 for its red (blue) level r in [0, 1]. Black, white
// and grey (the letterbox padding) give no box.
#pragma once

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace ibrflow::test {

struct TinyNet {
  std::filesystem::path cfg, weights, classes;
};

inline const char* tiny_darknet_cfg() {
  return "[net]\nwidth=32\nheight=32\nchannels=3\n\n"
         "[convolutional]\nbatch_normalize=1\nfilters=3\nsize=1\nstride=1\npad=0\nactivation=linear\n\n"
         "[convolutional]\nfilters=7\nsize=1\nstride=1\npad=0\nactivation=linear\n\n"
         "[maxpool]\nsize=8\nstride=8\npadding=0\n\n"
         "[yolo]\nmask=0\nanchors=8,8\nclasses=2\nnum=1\nthresh=0.01\n";
}

// Darknet's header (major, minor, revision; a 64-bit `seen` from 0.2 on),
// then the layers' floats in file order.
inline std::vector<float> tiny_darknet_floats() {
  std::vector<float> f = {0, 0, 0, 2, 2, 2, 0.5f, 0.5f, 0.5f, 4, 4, 4,  // biases, scales, means, variances
                          1, 0, 0, 0, 1, 0, 0,    0,    1};             // identity [out][in]
  const float tx = std::log(0.25f / 0.75f), ty = -tx;
  const std::vector<float> bias = {tx, ty, std::log(1.5f), std::log(0.5f), -10, -10, -10};
  const std::vector<float> w = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 20, -40, 20, 20, 0, -20, -20, 0, 20};
  f.insert(f.end(), bias.begin(), bias.end());
  f.insert(f.end(), w.begin(), w.end());
  return f;
}

inline void write_darknet_weights(const std::filesystem::path& file, const std::vector<float>& floats) {
  std::ofstream out(file, std::ios::binary);
  const std::int32_t version[3] = {0, 2, 5};
  const std::uint64_t seen = 0;
  out.write(reinterpret_cast<const char*>(version), sizeof version);
  out.write(reinterpret_cast<const char*>(&seen), sizeof seen);
  out.write(reinterpret_cast<const char*>(floats.data()), static_cast<std::streamsize>(floats.size() * sizeof(float)));
}

inline TinyNet write_tiny_darknet(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  TinyNet n{dir / "tiny.cfg", dir / "tiny.weights", dir / "tiny.names"};
  std::ofstream(n.cfg) << tiny_darknet_cfg();
  write_darknet_weights(n.weights, tiny_darknet_floats());
  std::ofstream(n.classes) << "car\nperson\n";
  return n;
}

inline double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
// The score of a patch of level `v` (0..255) in its colour's channel.
inline double tiny_score(int v) { return std::pow(sigmoid(20.0 * v / 255.0 - 10.0), 2); }

// A black image with filled patches: x, y, w, h and a BGR colour each.
struct Patch {
  cv::Rect rect;
  cv::Scalar bgr;
};
inline cv::Mat patch_image(cv::Size size, const std::vector<Patch>& patches) {
  cv::Mat img(size, CV_8UC3, cv::Scalar::all(0));
  for (const auto& p : patches) img(p.rect).setTo(p.bgr);
  return img;
}
inline cv::Scalar red(int v = 255) { return {0, 0, double(v)}; }
inline cv::Scalar blue(int v = 255) { return {double(v), 0, 0}; }

}  // namespace ibrflow::test
