#include "ibrflow/planes/plane_fit.h"

#include "ibrflow/depth_synthesis/support.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace ibrflow::planes {

using depth_synthesis::SplitMix64;

std::string_view to_string(Reject r) {
  switch (r) {
    case Reject::None:
      return "none";
    case Reject::NoSamples:
      return "no_samples";
    case Reject::TooFewSamples:
      return "too_few_samples";
    case Reject::TooFewFiltered:
      return "too_few_filtered";
    case Reject::Degenerate:
      return "degenerate";
    case Reject::Unstable:
      return "unstable";
    case Reject::Grazing:
      return "grazing";
    case Reject::BehindCamera:
      return "behind_camera";
  }
  return "?";
}

Eigen::Vector3d weighted_geometric_median(std::span<const Eigen::Vector3d> points, std::span<const double> weights) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double total = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (weights[i] > 0) {
      mean += weights[i] * points[i];
      total += weights[i];
    }
  if (!(total > 0)) return Eigen::Vector3d::Zero();
  mean /= total;
  double spread = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (weights[i] > 0) spread = std::max(spread, (points[i] - mean).norm());
  if (!(spread > 0)) return mean;
  // Weiszfeld: x ← Σ w_i x_i / |x_i − x| / Σ w_i / |x_i − x|. Clamping the
  // distance is the simple guard against an iterate sitting on a sample (the
  // exact fix, Vardi–Zhang, changes the result by less than the clamp).
  const double floor = 1e-12 * spread, tol = 1e-10 * spread;
  Eigen::Vector3d x = mean;
  for (int it = 0; it < 200; ++it) {
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    double den = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!(weights[i] > 0)) continue;
      const double w = weights[i] / std::max((points[i] - x).norm(), floor);
      num += w * points[i];
      den += w;
    }
    if (!(den > 0)) break;
    const Eigen::Vector3d next = num / den;
    const double step = (next - x).norm();
    x = next;
    if (step <= tol) break;
  }
  return x;
}

std::vector<int> sphere_filter(std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector2d> pixels,
                               std::span<const double> weights, const Footprint& fp, const Intrinsics& K,
                               double radius_factor) {
  const std::size_t n = points.size();
  std::vector<int> keep;
  keep.reserve(n);
  if (!(radius_factor > 0)) {
    for (std::size_t i = 0; i < n; ++i) keep.push_back(static_cast<int>(i));
    return keep;
  }
  // Gaussian weights relative to the largest one, so a tiny contour distance
  // cannot underflow all of them to zero.
  const double sd = std::max(fp.contour_distance, 0.5);
  std::vector<double> expo(n), w(n);
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (pixels[i] - fp.centroid).norm() / sd;
    expo[i] = -0.5 * r * r;
    if (weights[i] > 0) top = std::max(top, expo[i]);
  }
  for (std::size_t i = 0; i < n; ++i) w[i] = weights[i] > 0 ? weights[i] * std::exp(expo[i] - top) : 0.0;
  const Eigen::Vector3d c = weighted_geometric_median(points, w);
  if (!(c.z() > 0)) return keep;  // only when no weight is positive
  // The thesis' radius: the median's distance to its farthest pixel
  // unprojected at the median's depth, so it grows with the superpixel's
  // size and with depth. At least half a pixel's diagonal.
  double reach = 0.5 * std::sqrt(2.0) * c.z() / std::max(std::min(std::abs(K.fx), std::abs(K.fy)), 1e-300);
  for (const auto& h : fp.hull) reach = std::max(reach, (K.unproject(h, c.z()) - c).norm());
  const double radius = radius_factor * reach;
  for (std::size_t i = 0; i < n; ++i)
    if (weights[i] > 0 && (points[i] - c).norm() <= radius) keep.push_back(static_cast<int>(i));
  return keep;
}

double grazing_angle_deg(const Eigen::Vector3d& normal, const Eigen::Vector3d& ray) {
  const double nn = normal.norm() * ray.norm();
  if (!(nn > 0)) return 90.0;
  const double c = std::clamp(std::abs(normal.dot(ray)) / nn, 0.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

namespace {

struct Hypothesis {
  Eigen::Vector3d n;
  double d;
};

// A plane through three points; false when they are (numerically) collinear
// or coincide, which would leave the normal undefined.
bool plane_through(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, Hypothesis& h) {
  const Eigen::Vector3d u = b - a, v = c - a;
  const Eigen::Vector3d n = u.cross(v);
  const double len = n.norm();
  if (!(len > 1e-9 * u.norm() * v.norm()) || !(len > 0)) return false;
  h.n = n / len;
  h.d = -h.n.dot(a);
  return true;
}

// log of Eq. 3.6, Σ w_i exp(−r_i² / 2τ²), summed in the log domain so that a
// tiny τ, which underflows every term, still ranks hypotheses.
double log_score(const Hypothesis& h, std::span<const Eigen::Vector3d> pts, std::span<const double> logw,
                 double inv_two_tau2) {
  double m = -std::numeric_limits<double>::infinity(), s = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double r = h.n.dot(pts[i]) + h.d;
    const double t = logw[i] - r * r * inv_two_tau2;
    if (t > m) {
      s = s * std::exp(m - t) + 1.0;
      m = t;
    } else {
      s += std::exp(t - m);
    }
  }
  return m + std::log(s);
}

}  // namespace

PlaneFit fit_plane(std::span<const data::DepthSample> samples, const Footprint& fp, const Intrinsics& K,
                   const PlaneParams& p, std::uint64_t seed) {
  PlaneFit fit;
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector2d> px;
  std::vector<double> w;
  std::vector<std::pair<double, double>> depths;
  bool all_synthetic = true;
  for (const auto& s : samples) {
    if (!depth_synthesis::usable(s)) continue;
    const Eigen::Vector3d X = K.unproject(s.xy, s.depth);
    if (!X.allFinite()) continue;
    pts.push_back(X);
    px.push_back(s.xy);
    w.push_back(s.weight);
    depths.emplace_back(s.depth, s.weight);
    all_synthetic = all_synthetic && (s.flags & data::kSampleSynthetic);
  }
  fit.usable = static_cast<int>(pts.size());
  auto& pl = fit.plane;
  if (pts.empty()) {
    fit.reject = Reject::NoSamples;
    return fit;
  }
  pl.median_depth = depth_synthesis::weighted_median(depths);
  pl.n = Eigen::Vector3d(0, 0, 1);
  pl.d = -pl.median_depth;
  pl.flags = data::kFrontoValid | (all_synthetic ? data::kDepthSynthetic : 0);
  if (pts.size() < 3) {
    fit.reject = Reject::TooFewSamples;
    return fit;
  }

  const std::vector<int> keep = sphere_filter(pts, px, w, fp, K, p.sphere_radius_factor);
  fit.filtered = static_cast<int>(keep.size());
  if (keep.size() < 3) {
    fit.reject = Reject::TooFewFiltered;
    return fit;
  }
  std::vector<Eigen::Vector3d> kp;
  std::vector<double> kw, logw;
  for (const int i : keep) {
    kp.push_back(pts[static_cast<std::size_t>(i)]);
    kw.push_back(w[static_cast<std::size_t>(i)]);
    logw.push_back(std::log(w[static_cast<std::size_t>(i)]));
  }

  // τ floored so σ = 0 still accepts samples exactly on the plane; σ = ∞
  // gives τ = ∞: every hypothesis scores Σ w and all samples are inliers.
  const double tau = std::max(1e-12 * pl.median_depth, p.sigma * pl.median_depth);
  const double inv_two_tau2 = std::isinf(tau) ? 0.0 : 1.0 / (2.0 * tau * tau);

  const std::size_t n = kp.size();
  const double triples = static_cast<double>(n) * static_cast<double>(n - 1) * static_cast<double>(n - 2) / 6.0;
  bool have = false;
  Hypothesis best{}, h{};
  double best_score = -std::numeric_limits<double>::infinity();
  auto consider = [&](std::size_t a, std::size_t b, std::size_t c) {
    if (!plane_through(kp[a], kp[b], kp[c], h)) return;
    const double s = log_score(h, kp, logw, inv_two_tau2);
    if (!have || s > best_score) {
      best = h;
      best_score = s;
      have = true;
    }
  };
  if (triples <= std::max(p.ransac_iterations, 1)) {
    // Few samples: try every minimal set, which is exact and deterministic.
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        for (std::size_t c = b + 1; c < n; ++c) consider(a, b, c);
  } else {
    SplitMix64 rng(seed);
    for (int it = 0; it < p.ransac_iterations; ++it) {
      const std::size_t a = rng.below(n);
      std::size_t b = rng.below(n - 1);
      if (b >= a) ++b;
      std::size_t c = rng.below(n - 2);
      if (c >= std::min(a, b)) ++c;
      if (c >= std::max(a, b)) ++c;
      consider(a, b, c);
    }
  }
  if (!have) {
    fit.reject = Reject::Degenerate;
    return fit;
  }

  // Weighted SVD of the inliers, centred on their weighted mean; weights are
  // normalised so the singular values are spreads in scene units.
  std::vector<std::size_t> in;
  double wsum = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (std::abs(best.n.dot(kp[i]) + best.d) <= tau) {
      in.push_back(i);
      wsum += kw[i];
    }
  if (in.size() < 3 || !(wsum > 0)) {
    fit.reject = Reject::Degenerate;
    return fit;
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto i : in) c += kw[i] * kp[i];
  c /= wsum;
  Eigen::Matrix<double, Eigen::Dynamic, 3> A(static_cast<Eigen::Index>(in.size()), 3);
  for (std::size_t r = 0; r < in.size(); ++r)
    A.row(static_cast<Eigen::Index>(r)) = std::sqrt(kw[in[r]] / wsum) * (kp[in[r]] - c).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 3>> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  pl.inliers = static_cast<int>(in.size());
  if (!(sv(0) > 0) || !(sv(1) > 1e-9 * sv(0))) {
    fit.reject = Reject::Degenerate;  // the inliers lie on a line
    return fit;
  }
  pl.stability = sv(2) / sv(1);
  Eigen::Vector3d normal = svd.matrixV().col(2).normalized();
  const Eigen::Vector3d ray = K.ray(fp.centroid);
  if (normal.dot(ray) < 0) normal = -normal;
  const double d = -normal.dot(c);
  fit.grazing_deg = grazing_angle_deg(normal, ray);
  if (pl.stability > p.max_singular_ratio)
    fit.reject = Reject::Unstable;
  else if (fit.grazing_deg > p.max_grazing_deg)
    fit.reject = Reject::Grazing;
  else if (!(d < 0))
    fit.reject = Reject::BehindCamera;
  else {
    fit.reject = Reject::None;
    pl.n = normal;
    pl.d = d;
    pl.flags |= data::kPlaneValid;
  }
  return fit;
}

}  // namespace ibrflow::planes
