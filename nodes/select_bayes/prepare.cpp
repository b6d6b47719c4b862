// What is built once per view before any superpixel is scored: the warp
// source view and SWARP systems, the float image, the reference depth map
// for the visibility test, and per-superpixel pixel and real-sample lists.
#include "ibrflow/select_bayes/bayes.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace ibrflow::select_bayes {

std::string_view to_string(Prior p) { return p == Prior::Beta ? "beta" : "uniform"; }
std::string_view to_string(Visibility v) { return v == Visibility::SameSurface ? "same_surface" : "occlusion"; }

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("select_bayes: " + what);
}

bool positive(double x) { return x > 0 && std::isfinite(x); }

// Groups item indices by key into CSR form (start has count + 1 entries).
template <class KeyOf>
std::vector<int> group_starts(std::size_t items, int count, KeyOf key) {
  std::vector<int> start(static_cast<std::size_t>(count) + 1, 0);
  for (std::size_t k = 0; k < items; ++k) ++start[static_cast<std::size_t>(key(k)) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  return start;
}

void group_pixels(const cv::Mat& labels, int count, PreparedView& v) {
  const auto n = static_cast<std::size_t>(labels.total());
  const int* id = labels.ptr<int>();
  v.pixel_start = group_starts(n, count, [&](std::size_t k) { return id[k]; });
  std::vector<int> fill(v.pixel_start.begin(), v.pixel_start.end() - 1);
  v.pixel_ids.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    v.pixel_ids[static_cast<std::size_t>(fill[static_cast<std::size_t>(id[k])]++)] = static_cast<int>(k);
}

bool usable_real(const data::DepthSample& d) {
  return !(d.flags & data::kSampleSynthetic) && positive(d.depth) && d.xy.allFinite();
}

void group_real_samples(const data::DepthSampleView& samples, int count, PreparedView& v) {
  std::vector<data::DepthSample> real;
  for (const auto& d : samples.samples)
    if (usable_real(d)) real.push_back(d);
  v.real_start = group_starts(real.size(), count, [&](std::size_t k) { return real[k].superpixel; });
  std::vector<int> fill(v.real_start.begin(), v.real_start.end() - 1);
  v.real.resize(real.size());
  for (const auto& d : real) v.real[static_cast<std::size_t>(fill[static_cast<std::size_t>(d.superpixel)]++)] = d;
}

cv::Mat float_bgr(const cv::Mat& image, const std::string& view) {
  require(image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3 || image.channels() == 4),
          "view '" + view + "': the image must be 8-bit with 1, 3 or 4 channels");
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 4)
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  else
    bgr = image;
  cv::Mat out;
  bgr.convertTo(out, CV_32FC3);
  return out;
}

}  // namespace

void check_params(const BayesParams& p) {
  require(p.neighbours >= 0, "neighbours must be >= 0, got " + std::to_string(p.neighbours));
  require(p.window >= 1, "window must be >= 1, got " + std::to_string(p.window));
  require(positive(p.sigma_geom), "sigma_geom must be finite and > 0");
  require(positive(p.sigma_photo_planar), "sigma_photo_planar must be finite and > 0");
  require(positive(p.sigma_photo_swarp), "sigma_photo_swarp must be finite and > 0");
  require(p.visibility_tolerance >= 0 && std::isfinite(p.visibility_tolerance),
          "visibility_tolerance must be finite and >= 0");
  require(p.min_visible >= 0 && p.min_visible <= 1, "min_visible must be in [0, 1]");
  require(p.min_mapped >= 0 && p.min_mapped <= 1, "min_mapped must be in [0, 1]");
  require(p.pixel_stride >= 1, "pixel_stride must be >= 1");
  for (double x : {p.beta.alpha1, p.beta.beta1, p.beta.alpha2, p.beta.beta2})
    require(x >= 1 && std::isfinite(x), "the Beta prior's alpha and beta must be finite and >= 1");
}

std::span<const int> PreparedView::pixels_of(int s) const {
  const auto a = static_cast<std::size_t>(pixel_start[static_cast<std::size_t>(s)]);
  const auto b = static_cast<std::size_t>(pixel_start[static_cast<std::size_t>(s) + 1]);
  return std::span<const int>(pixel_ids).subspan(a, b - a);
}

std::span<const data::DepthSample> PreparedView::real_of(int s) const {
  const auto a = static_cast<std::size_t>(real_start[static_cast<std::size_t>(s)]);
  const auto b = static_cast<std::size_t>(real_start[static_cast<std::size_t>(s) + 1]);
  return std::span<const data::DepthSample>(real).subspan(a, b - a);
}

cv::Mat reference_depth(const data::Camera& cam, const cv::Mat& segmentation, const data::PlaneView& planes) {
  cv::Mat depth(segmentation.size(), CV_64F, cv::Scalar(0));
  const int count = static_cast<int>(planes.planes.size());
  for (int y = 0; y < segmentation.rows; ++y) {
    const int* id = segmentation.ptr<int>(y);
    double* out = depth.ptr<double>(y);
    for (int x = 0; x < segmentation.cols; ++x) {
      if (id[x] < 0 || id[x] >= count) continue;
      const data::SuperpixelPlane& pl = planes.planes[static_cast<std::size_t>(id[x])];
      if (pl.flags & data::kPlaneValid) {
        const Eigen::Vector3d ray((x + 0.5 - cam.cx) / cam.fx, (y + 0.5 - cam.cy) / cam.fy, 1.0);
        const double z = -pl.d / pl.n.dot(ray);  // ray.z = 1: the ray parameter is camera Z
        if (positive(z)) {
          out[x] = z;
          continue;
        }
      }
      if ((pl.flags & data::kFrontoValid) && positive(pl.median_depth)) out[x] = pl.median_depth;
    }
  }
  return depth;
}

PreparedView prepare_view(const ViewInput& in, const BayesParams& p) {
  const std::string& name = in.camera.name;
  const cv::Size size(in.camera.width, in.camera.height);
  require(in.segmentation.labels.type() == CV_32S && in.segmentation.labels.size() == size,
          "view '" + name + "': the superpixel label image must be int32 and " + std::to_string(size.width) + "x" +
              std::to_string(size.height));
  require(in.image.size() == size, "view '" + name + "': the image is " + std::to_string(in.image.cols) + "x" +
                                       std::to_string(in.image.rows) + " but the camera is " +
                                       std::to_string(size.width) + "x" + std::to_string(size.height));
  const int count = static_cast<int>(in.segmentation.superpixels.size());
  double lo = 0, hi = 0;
  if (!in.segmentation.labels.empty()) cv::minMaxLoc(in.segmentation.labels, &lo, &hi);
  require(lo >= 0 && hi < count, "view '" + name + "': label image ids span " + std::to_string(int(lo)) + ".." +
                                     std::to_string(int(hi)) + " but there are " + std::to_string(count) +
                                     " superpixels");
  PreparedView v;
  v.source = warp::make_source_view(in.camera, in.segmentation, in.samples, in.planes);
  v.swarp = warp::prepare_swarp(v.source, p.warp, p.solver);
  v.image = float_bgr(in.image, name);
  v.reference_depth = reference_depth(in.camera, in.segmentation.labels, in.planes);
  const cv::Mat labels =
      in.segmentation.labels.isContinuous() ? in.segmentation.labels : in.segmentation.labels.clone();
  group_pixels(labels, count, v);
  group_real_samples(in.samples, count, v);
  return v;
}

bool visible_in(const PreparedView& target, const Eigen::Vector2d& px, double depth, double tolerance,
                Visibility test) {
  const data::Camera& c = target.camera();
  if (!positive(depth) || !px.allFinite()) return false;
  if (!(px.x() >= 0 && px.y() >= 0 && px.x() < c.width && px.y() < c.height)) return false;
  const double ref = target.reference_depth.at<double>(static_cast<int>(px.y()), static_cast<int>(px.x()));
  if (!(ref > 0)) return true;  // no reconstruction there: no evidence of occlusion
  if (test == Visibility::Occlusion) return depth <= (1 + tolerance) * ref;
  return std::abs(depth - ref) <= tolerance * ref;
}

std::vector<int> neighbour_views(std::span<const data::Camera> cams, int j, int count) {
  const data::Camera& cj = cams[static_cast<std::size_t>(j)];
  const Eigen::Vector3d dir_j = cj.R.row(2).transpose();  // camera +Z in world
  const Eigen::Vector3d centre_j = cj.centre();
  std::vector<std::pair<double, int>> cand;
  for (int i = 0; i < static_cast<int>(cams.size()); ++i) {
    if (i == j) continue;
    const data::Camera& ci = cams[static_cast<std::size_t>(i)];
    if (!(ci.R.row(2).dot(dir_j.transpose()) > 0)) continue;
    cand.emplace_back((ci.centre() - centre_j).norm(), i);
  }
  std::stable_sort(cand.begin(), cand.end());
  if (count > 0 && static_cast<int>(cand.size()) > count) cand.resize(static_cast<std::size_t>(count));
  std::vector<int> out;
  for (const auto& c : cand) out.push_back(c.second);
  return out;
}

}  // namespace ibrflow::select_bayes
