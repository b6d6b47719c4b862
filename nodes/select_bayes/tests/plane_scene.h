// Constructed inputs for the labelling tests: a textured world plane seen by
// cameras in a row (all looking down +Z), rendered exactly by ray casting;
// grid superpixels; exact real samples on the plane; exact planes.
#pragma once

#include "ibrflow_test/grid_view.h"
#include "ibrflow/select_bayes/bayes.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace ibrflow::select_bayes::test {

struct World {
  Eigen::Vector3d n = Eigen::Vector3d(0, 0, 1);  // n.X + d = 0, world frame
  double d = -3;
};

// A fronto-parallel wall at Z = 3, or a plane through (0, 0, 3) turned by `deg` about +Y.
inline World wall() { return {}; }
inline World slanted(double deg) {
  const double a = deg * std::numbers::pi / 180;
  const Eigen::Vector3d n(std::sin(a), 0, std::cos(a));
  return {n, -3 * n.z()};
}

struct Layout {
  int width = 96, height = 72, cell_w = 12, cell_h = 12;
  double f = 80;
  int samples_per_axis = 3;  // real samples per superpixel: this squared
};

inline data::Camera camera_at(int i, double x, const Layout& l) {
  data::Camera c;
  c.name = "cam" + std::to_string(i);
  c.width = l.width, c.height = l.height;
  c.fx = c.fy = l.f;
  c.cx = l.width / 2.0, c.cy = l.height / 2.0;
  c.t = -Eigen::Vector3d(x, 0, 0);  // R = I: centre (x, 0, 0)
  return c;
}

// Smooth but busy colour pattern on world points: wavelengths of a few pixels at depth 3.
inline cv::Vec3b texture(const Eigen::Vector3d& X) {
  const double k = 2 * std::numbers::pi;
  auto ch = [&](double a, double b, double c) {
    const double v =
        128 + 55 * std::sin(k * (X.x() / a + X.z() / (1.7 * a))) + 45 * std::sin(k * (X.y() / b + 0.3 * X.x() / b) + c);
    return static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
  };
  return {ch(0.23, 0.19, 0.5), ch(0.31, 0.17, 1.7), ch(0.19, 0.29, 2.9)};
}

// Camera-space point of the plane on the ray through pixel (x, y); nullopt when missed.
inline std::optional<Eigen::Vector3d> hit(const data::Camera& c, const World& w, double x, double y) {
  const Eigen::Vector3d r((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1);
  const Eigen::Vector3d nc = c.R * w.n;
  const double dc = w.d - nc.dot(c.t);
  const double den = nc.dot(r);
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double z = -dc / den;
  if (!(z > 0)) return std::nullopt;
  return z * r;
}

inline cv::Mat render(const data::Camera& c, const World& w) {
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      if (const auto X = hit(c, w, x + 0.5, y + 0.5)) img.at<cv::Vec3b>(y, x) = texture(c.R.transpose() * (*X - c.t));
  return img;
}

// The plane in camera coordinates, oriented away from the camera (d < 0).
inline data::SuperpixelPlane camera_plane(const data::Camera& c, const World& w, double median) {
  data::SuperpixelPlane p;
  p.n = c.R * w.n;
  p.d = w.d - p.n.dot(c.t);
  if (p.d > 0) p.n = -p.n, p.d = -p.d;
  p.median_depth = median;
  p.inliers = 9;
  p.flags = data::kPlaneValid | data::kFrontoValid;
  return p;
}

inline ViewInput make_view(int i, double x, const World& w, const Layout& l = {}) {
  ViewInput v;
  v.camera = camera_at(i, x, l);
  v.segmentation = ibrflow::test::grid_view(l.width / l.cell_w, l.height / l.cell_h, l.cell_w, l.cell_h, v.camera.name);
  v.image = render(v.camera, w);
  v.samples.name = v.planes.name = v.camera.name;
  v.samples.superpixels = static_cast<int>(v.segmentation.superpixels.size());
  const int k = l.samples_per_axis;
  for (const auto& sp : v.segmentation.superpixels) {
    std::vector<double> depths;
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b) {
        data::DepthSample s;
        s.superpixel = sp.id;
        s.xy = {sp.bbox.x + (a + 0.5) * sp.bbox.width / k, sp.bbox.y + (b + 0.5) * sp.bbox.height / k};
        const auto X = hit(v.camera, w, s.xy.x(), s.xy.y());
        if (!X) continue;
        s.depth = X->z();
        depths.push_back(s.depth);
        v.samples.samples.push_back(s);
      }
    double median = 0;
    if (!depths.empty()) {
      std::nth_element(depths.begin(), depths.begin() + static_cast<long>(depths.size() / 2), depths.end());
      median = depths[depths.size() / 2];
    }
    data::SuperpixelPlane p = camera_plane(v.camera, w, median);
    if (depths.empty()) p = {};
    v.planes.planes.push_back(p);
  }
  return v;
}

inline std::vector<ViewInput> make_views(const std::vector<double>& xs, const World& w, const Layout& l = {}) {
  std::vector<ViewInput> out;
  for (std::size_t i = 0; i < xs.size(); ++i) out.push_back(make_view(static_cast<int>(i), xs[i], w, l));
  return out;
}

// Makes every sample of superpixel s synthetic and leaves it only its median depth.
inline void make_synthetic(ViewInput& v, int s) {
  for (auto& d : v.samples.samples)
    if (d.superpixel == s) d.flags = data::kSampleSynthetic, d.weight = 0.5;
  auto& p = v.planes.planes[static_cast<std::size_t>(s)];
  p.flags = data::kFrontoValid | data::kDepthSynthetic;
  p.n = {0, 0, 1};
  p.d = -p.median_depth;
}

inline std::vector<PreparedView> prepare(const std::vector<ViewInput>& in, const BayesParams& p = {}) {
  std::vector<PreparedView> out;
  for (const auto& v : in) out.push_back(prepare_view(v, p));
  return out;
}

inline std::vector<data::LabelView> label(const std::vector<ViewInput>& in, const BayesParams& p = {}) {
  const auto views = prepare(in, p);
  return label_views(views, p);
}

// Posterior of label l from the stored log posteriors.
inline double posterior(const data::SuperpixelLabel& s, int l) {
  std::array<double, 3> lp{};
  for (std::size_t k = 0; k < 3; ++k) lp[k] = s.log_likelihood[k] <= data::kLogZero ? kNegInf : s.log_likelihood[k];
  const double z = log_sum_exp(lp);
  return lp[static_cast<std::size_t>(l)] == kNegInf ? 0.0 : std::exp(lp[static_cast<std::size_t>(l)] - z);
}

}  // namespace ibrflow::select_bayes::test
