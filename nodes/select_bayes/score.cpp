// Scoring one superpixel in its neighbour views (the rules are in bayes.h)
// and the parallel loop over all superpixels of all views.
#include "ibrflow/select_bayes/bayes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

namespace ibrflow::select_bayes {
namespace {

constexpr double kWorstMse = 255.0 * 255.0;
constexpr int kFPLAN = 0, kPLAN = 1, kSWARP = 2;

// Enough items out of `total` for a fraction: at least one, at least fraction * total.
bool enough(int count, int total, double fraction) {
  return count >= 1 && count >= static_cast<int>(std::ceil(fraction * total - 1e-9));
}

// A real sample seen from the target: where it is in j, where it projects in i.
struct SampleImage {
  Eigen::Vector2d xj, xi;
};

// The real samples of s that are visible in the target, projected.
std::vector<SampleImage> visible_samples(std::span<const data::DepthSample> real, const data::Camera& src,
                                         const PreparedView& dst, const warp::RelativePose& pose,
                                         const BayesParams& p) {
  std::vector<SampleImage> out;
  for (const auto& d : real) {
    const Eigen::Vector3d xj((d.xy.x() - src.cx) / src.fx, (d.xy.y() - src.cy) / src.fy, 1.0);
    const Eigen::Vector3d xt = pose.R * (d.depth * xj) + pose.t;
    if (!(xt.z() > 0)) continue;
    const Eigen::Vector2d xi = dst.camera().project_camera(xt);
    if (visible_in(dst, xi, xt.z(), p.visibility_tolerance, p.visibility)) out.push_back({d.xy, xi});
  }
  return out;
}

Eigen::Vector2d pixel_centre(int id, int width) { return {id % width + 0.5, id / width + 0.5}; }

// Fraction test on the strided pixels mapped by `m` (superpixels without real samples).
bool pixels_visible(const warp::SuperpixelMap& m, std::span<const int> pixels, int width, const PreparedView& dst,
                    const BayesParams& p) {
  int seen = 0;
  for (int id : pixels) {
    const auto q = m.map(pixel_centre(id, width));
    if (q && visible_in(dst, q->head<2>(), q->z(), p.visibility_tolerance, p.visibility)) ++seen;
  }
  return enough(seen, static_cast<int>(pixels.size()), p.min_visible);
}

cv::Vec3f bilinear(const cv::Mat& img, double x, double y) {
  // Pixel centres are at integer + 0.5.
  const double fx = std::clamp(x - 0.5, 0.0, img.cols - 1.0);
  const double fy = std::clamp(y - 0.5, 0.0, img.rows - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
  const float ax = static_cast<float>(fx - x0), ay = static_cast<float>(fy - y0);
  const cv::Vec3f a = img.at<cv::Vec3f>(y0, x0) * (1 - ax) + img.at<cv::Vec3f>(y0, x1) * ax;
  const cv::Vec3f b = img.at<cv::Vec3f>(y1, x0) * (1 - ax) + img.at<cv::Vec3f>(y1, x1) * ax;
  return a * (1 - ay) + b * ay;
}

double photometric_mse(const warp::SuperpixelMap& m, const PreparedView& src, const PreparedView& dst,
                       std::span<const int> pixels, double min_mapped) {
  const int w = src.camera().width;
  const data::Camera& t = dst.camera();
  double sum = 0;
  int mapped = 0;
  for (int id : pixels) {
    const auto q = m.map(pixel_centre(id, w));
    if (!q || !(q->z() > 0) || !q->allFinite()) continue;
    if (!(q->x() >= 0 && q->y() >= 0 && q->x() < t.width && q->y() < t.height)) continue;
    const cv::Vec3f d = bilinear(dst.image, q->x(), q->y()) - src.image.at<cv::Vec3f>(id / w, id % w);
    sum += (double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]) / 3.0;
    ++mapped;
  }
  if (!enough(mapped, static_cast<int>(pixels.size()), min_mapped)) return kWorstMse;
  return sum / mapped;
}

double geometric_log(const warp::SuperpixelMap& m, std::span<const SampleImage> samples, double diagonal,
                     double sigma) {
  if (samples.empty()) return 0;  // p_geom = 1: nothing to measure with
  double sum = 0;
  for (const auto& x : samples) {
    double d = diagonal;
    if (m.valid())
      if (const auto q = m.map(x.xj); q && q->allFinite()) d = std::min(diagonal, (q->head<2>() - x.xi).norm());
    sum += log_gaussian(d, sigma);
  }
  return sum / static_cast<double>(samples.size());
}

std::vector<int> strided(std::span<const int> pixels, int stride) {
  std::vector<int> out;
  out.reserve(pixels.size() / static_cast<std::size_t>(stride) + 1);
  for (std::size_t k = 0; k < pixels.size(); k += static_cast<std::size_t>(stride)) out.push_back(pixels[k]);
  return out;
}

std::array<bool, 3> possible_labels(const PreparedView& src, int s, bool has_real) {
  const warp::SuperpixelGeometry& g = src.source.superpixels[static_cast<std::size_t>(s)];
  const bool fronto = (g.plane.flags & data::kFrontoValid) && g.plane.median_depth > 0;
  const bool plan = (g.plane.flags & data::kPlaneValid) && has_real;
  return {fronto, plan, src.swarp[static_cast<std::size_t>(s)].valid()};
}

double plan_log_prior(const PreparedView& src, int s, const BayesParams& p) {
  if (p.prior == Prior::Uniform) return 0;
  const data::Camera& c = src.camera();
  std::vector<Eigen::Vector3d> pts;
  for (const auto& d : src.real_of(s))
    pts.push_back(d.depth * Eigen::Vector3d((d.xy.x() - c.cx) / c.fx, (d.xy.y() - c.cy) / c.fy, 1.0));
  return log_plan_prior(planarity(pts), p.beta);
}

}  // namespace

SuperpixelScore score_superpixel(std::span<const PreparedView> views, int j, int s, std::span<const int> neighbours,
                                 const BayesParams& p) {
  const PreparedView& src = views[static_cast<std::size_t>(j)];
  const auto real = src.real_of(s);
  SuperpixelScore sc;
  sc.real_samples = static_cast<int>(real.size());
  sc.possible = possible_labels(src, s, !real.empty());
  const auto& plane = src.source.superpixels[static_cast<std::size_t>(s)].plane;
  if (real.empty()) sc.flags |= kFlagNoRealSamples;
  if (!(plane.flags & data::kPlaneValid)) sc.flags |= kFlagNoPlane;
  sc.log_prior[kPLAN] = plan_log_prior(src, s, p);
  for (int l = 0; l < 3; ++l) sc.log_likelihood[std::size_t(l)] = sc.possible[std::size_t(l)] ? 0.0 : kNegInf;
  if (!sc.possible[kFPLAN] && !sc.possible[kPLAN] && !sc.possible[kSWARP]) {
    sc.flags |= kFlagNoDepth;
    return sc;
  }
  const std::vector<int> pixels = strided(src.pixels_of(s), p.pixel_stride);
  const warp::SwarpSystem* system = &src.swarp[static_cast<std::size_t>(s)];
  for (int i : neighbours) {
    const PreparedView& dst = views[static_cast<std::size_t>(i)];
    const warp::RelativePose pose = warp::relative_pose(src.camera(), dst.camera());
    std::array<warp::SuperpixelMap, 3> maps;
    for (int l = 0; l < 3; ++l)
      if (sc.possible[std::size_t(l)])
        maps[std::size_t(l)] = warp::map_superpixel(src.source, s, static_cast<warp::Method>(l), dst.camera(), system);

    const std::vector<SampleImage> seen = visible_samples(real, src.camera(), dst, pose, p);
    bool scored = false;
    if (!real.empty()) {
      scored = enough(static_cast<int>(seen.size()), static_cast<int>(real.size()), p.min_visible);
    } else {
      const warp::SuperpixelMap& probe = maps[kFPLAN].valid() ? maps[kFPLAN] : maps[kSWARP];
      scored = probe.valid() && pixels_visible(probe, pixels, src.camera().width, dst, p);
    }
    if (!scored) continue;
    ++sc.views;
    const double diagonal = std::hypot(double(dst.camera().width), double(dst.camera().height));
    for (int l = 0; l < 3; ++l) {
      if (!sc.possible[std::size_t(l)]) continue;
      const warp::SuperpixelMap& m = maps[std::size_t(l)];
      const double mse = m.valid() ? photometric_mse(m, src, dst, pixels, p.min_mapped) : kWorstMse;
      const double sigma2 = l == kSWARP ? p.sigma_photo_swarp : p.sigma_photo_planar;
      sc.log_likelihood[std::size_t(l)] += geometric_log(m, seen, diagonal, p.sigma_geom) + log_gaussian(mse, sigma2);
    }
  }
  return sc;
}

data::SuperpixelLabel decide(const SuperpixelScore& sc) {
  data::SuperpixelLabel out;
  out.views = sc.views;
  out.real_samples = sc.real_samples;
  out.flags = sc.flags;
  std::array<double, 3> lp{};
  for (std::size_t l = 0; l < 3; ++l) lp[l] = sc.possible[l] ? sc.log_likelihood[l] + sc.log_prior[l] : kNegInf;
  if (sc.views > 0) {
    const Posterior post = map_label(lp);
    out.label = post.label;
    out.probability = post.probability;
  } else if (sc.possible[kFPLAN] || sc.possible[kSWARP]) {
    out.flags |= kFlagFallback;
    out.label = sc.possible[kFPLAN] ? kFPLAN : kSWARP;
    const double z = log_sum_exp(lp);
    const double own = lp[static_cast<std::size_t>(out.label)];
    out.probability = own == kNegInf ? 0.0 : std::exp(own - z);
  } else {
    out.flags |= kFlagFallback;
    out.label = data::kLabelNone;
  }
  for (std::size_t l = 0; l < 3; ++l) out.log_likelihood[l] = lp[l] == kNegInf ? data::kLogZero : lp[l];
  return out;
}

std::vector<data::LabelView> label_views(std::span<const PreparedView> views, const BayesParams& p, const Hooks& hooks,
                                         int first, int last) {
  check_params(p);
  const int n = static_cast<int>(views.size());
  if (last < 0) last = n;
  if (first < 0 || first > last || last > n)
    throw std::invalid_argument("label_views: views [" + std::to_string(first) + ", " + std::to_string(last) + ") of " +
                                std::to_string(n));
  std::vector<data::Camera> cams;
  for (const auto& v : views) cams.push_back(v.camera());
  std::size_t total = 0;
  for (int j = first; j < last; ++j)
    total += static_cast<std::size_t>(views[static_cast<std::size_t>(j)].superpixels());
  for (int j = first; j < last; ++j)
    for (int k : neighbour_views(cams, j, p.neighbours))
      if (views[static_cast<std::size_t>(k)].image.empty() || views[static_cast<std::size_t>(j)].image.empty())
        throw std::invalid_argument("label_views: view " + std::to_string(k) + " ('" +
                                    cams[static_cast<std::size_t>(k)].name + "'), or view " + std::to_string(j) +
                                    " it is a neighbour of, is not prepared");
  std::vector<data::LabelView> out(static_cast<std::size_t>(last - first));
  std::atomic<std::size_t> done{0};
  std::mutex mu;
  std::size_t reported = 0;
  tbb::parallel_for(static_cast<std::size_t>(first), static_cast<std::size_t>(last), [&](std::size_t j) {
    const std::vector<int> nb = neighbour_views(cams, static_cast<int>(j), p.neighbours);
    data::LabelView& lv = out[j - static_cast<std::size_t>(first)];
    lv.name = cams[j].name;
    lv.labels.resize(static_cast<std::size_t>(views[j].superpixels()));
    tbb::parallel_for(tbb::blocked_range<int>(0, views[j].superpixels(), 64), [&](const tbb::blocked_range<int>& r) {
      if (hooks.check_cancel) hooks.check_cancel();
      for (int s = r.begin(); s != r.end(); ++s)
        lv.labels[static_cast<std::size_t>(s)] = decide(score_superpixel(views, static_cast<int>(j), s, nb, p));
      const std::size_t now = done += static_cast<std::size_t>(r.size());
      if (!hooks.progress) return;
      std::lock_guard lk(mu);
      if (now * 100 >= reported * 100 + total || now == total) {  // at most ~100 reports
        reported = now;
        hooks.progress(total ? double(now) / double(total) : 1.0, "labelled " + lv.name);
      }
    });
  });
  return out;
}

}  // namespace ibrflow::select_bayes
