#include "ibrflow/floor/floor.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ibrflow::floor {
namespace {

// Bilinear BGR at a pixel position (pixel centres at +0.5); false outside.
bool sample_bgr(const cv::Mat& im, double x, double y, Eigen::Vector3d& out) {
  const double u = x - 0.5, v = y - 0.5;
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= im.cols || y0 + 1 >= im.rows) return false;
  const double a = u - x0, b = v - y0;
  const auto at = [&](int yy, int xx) {
    const cv::Vec3b p = im.at<cv::Vec3b>(yy, xx);
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  out = (1 - b) * ((1 - a) * at(y0, x0) + a * at(y0, x0 + 1)) + b * ((1 - a) * at(y0 + 1, x0) + a * at(y0 + 1, x0 + 1));
  return true;
}

}  // namespace

std::vector<int> nearest_views(const std::vector<const data::Camera*>& cameras, std::size_t i, int count) {
  std::vector<std::pair<double, int>> d;
  for (std::size_t j = 0; j < cameras.size(); ++j)
    if (j != i) d.emplace_back((cameras[j]->centre() - cameras[i]->centre()).squaredNorm(), static_cast<int>(j));
  std::sort(d.begin(), d.end());
  std::vector<int> out;
  for (std::size_t k = 0; k < d.size() && static_cast<int>(k) < count; ++k) out.push_back(d[k].second);
  return out;
}

std::vector<double> floor_consistency(const data::Camera& camera, const cv::Mat& image,
                                      const data::SuperpixelView& view, const FloorPlane& floor,
                                      const std::vector<const data::Camera*>& others,
                                      const std::vector<const cv::Mat*>& other_images, const LabelOptions& o) {
  const int S = static_cast<int>(view.superpixels.size());
  std::vector<double> out(static_cast<std::size_t>(S), -1.0);
  if (!floor.found || image.empty() || others.empty() || !(o.photo_sigma > 0)) return out;
  if (image.type() != CV_8UC3 || image.size() != view.labels.size())
    throw std::invalid_argument("floor: view '" + view.name + "': its image is not 8-bit BGR of its labels' size");
  for (const cv::Mat* m : other_images)
    if (m->type() != CV_8UC3)
      throw std::invalid_argument("floor: a neighbour of view '" + view.name + "' is not 8-bit BGR");
  constexpr int kGrid = 8;  // up to 8 x 8 pixels per superpixel
  for (int s = 0; s < S; ++s) {
    const data::Superpixel& sp = view.superpixels[static_cast<std::size_t>(s)];
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pts;  // floor point, its colour here
    for (int j = 0; j < kGrid; ++j)
      for (int i = 0; i < kGrid; ++i) {
        const int px = std::clamp(static_cast<int>(sp.bbox.x + (i + 0.5) * sp.bbox.width / kGrid), 0, image.cols - 1);
        const int py = std::clamp(static_cast<int>(sp.bbox.y + (j + 0.5) * sp.bbox.height / kGrid), 0, image.rows - 1);
        if (view.labels.at<int>(py, px) != s) continue;
        const Eigen::Vector3d C = camera.centre(), r = camera.ray(px + 0.5, py + 0.5);
        const double denom = floor.normal.dot(r);
        if (!(denom < -1e-9)) continue;
        const double t = -floor.signed_distance(C) / denom;
        if (!(t > 0) || !std::isfinite(t)) continue;
        const cv::Vec3b c = image.at<cv::Vec3b>(py, px);
        pts.emplace_back(C + t * r, Eigen::Vector3d(c[0], c[1], c[2]));
      }
    if (pts.empty()) continue;
    // The best view, not the mean: a car in front of the road in one
    // neighbour must not make the road look inconsistent.
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < others.size(); ++k) {
      double sum = 0;
      long n = 0;
      for (const auto& [X, c] : pts) {
        Eigen::Vector2d uv;
        Eigen::Vector3d there;
        if (!others[k]->project(X, uv) || !sample_bgr(*other_images[k], uv.x(), uv.y(), there)) continue;
        sum += (there - c).cwiseAbs().mean(), ++n;
      }
      // Half of the points must land in the view for it to judge.
      if (2 * n >= static_cast<long>(pts.size()) && n > 0) best = std::min(best, sum / static_cast<double>(n));
    }
    if (std::isfinite(best))
      out[static_cast<std::size_t>(s)] = std::exp(-(best / o.photo_sigma) * (best / o.photo_sigma));
  }
  return out;
}

}  // namespace ibrflow::floor
