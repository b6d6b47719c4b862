#include "ibrflow/floor/floor.h"

#include "ibrflow/depth_errors/expansion.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ibrflow::floor {
namespace {

std::vector<std::vector<Eigen::Vector3d>> real_points(const data::Camera& c, const data::DepthSampleView& v,
                                                      int superpixels) {
  std::vector<std::vector<Eigen::Vector3d>> out(static_cast<std::size_t>(superpixels));
  const Eigen::Matrix3d Kinv = c.K().inverse();
  for (const auto& s : v.samples) {
    if (s.flags & data::kSampleSynthetic) continue;
    if (s.superpixel < 0 || s.superpixel >= superpixels)
      throw std::invalid_argument("floor: view '" + v.name + "' has a sample of superpixel " +
                                  std::to_string(s.superpixel) + " of " + std::to_string(superpixels));
    const Eigen::Vector3d xc = s.depth * (Kinv * Eigen::Vector3d(s.xy.x(), s.xy.y(), 1));
    out[static_cast<std::size_t>(s.superpixel)].push_back(c.R.transpose() * (xc - c.t));
  }
  return out;
}

// Where the ray through pixel (x, y) meets the floor: its camera depth, or
// -1 when it does not in front of the camera.
double floor_depth(const data::Camera& c, double x, double y, const FloorPlane& f) {
  const Eigen::Vector3d C = c.centre(), r = c.ray(x, y);
  const double denom = f.normal.dot(r);
  if (!(denom < -1e-9)) return -1;  // parallel, or rising away from the floor
  const double t = -f.signed_distance(C) / denom;
  if (!(t > 0)) return -1;
  return c.to_camera(C + t * r).z();
}

}  // namespace

// A small EM for diagonal-free (full covariance) Gaussian mixtures in Lab.
std::vector<Appearance::Gaussian> Appearance::fit(const std::vector<Eigen::Vector3d>& x, int k) {
  std::vector<Gaussian> g;
  const int n = static_cast<int>(x.size());
  if (k < 1 || n < 2 * k) return g;
  // Initial means: points spread along the sorted lightness.
  std::vector<Eigen::Vector3d> sorted = x;
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.x() < b.x(); });
  std::vector<Eigen::Vector3d> mean(static_cast<std::size_t>(k));
  std::vector<Eigen::Matrix3d> cov(static_cast<std::size_t>(k), Eigen::Matrix3d::Identity() * 25);
  std::vector<double> w(static_cast<std::size_t>(k), 1.0 / k);
  for (int j = 0; j < k; ++j)
    mean[static_cast<std::size_t>(j)] = sorted[static_cast<std::size_t>((2 * j + 1) * n / (2 * k))];
  std::vector<double> resp(static_cast<std::size_t>(n) * k);
  for (int it = 0; it < 30; ++it) {
    for (int i = 0; i < n; ++i) {
      double mx = -std::numeric_limits<double>::infinity();
      for (int j = 0; j < k; ++j) {
        const Eigen::Vector3d d = x[static_cast<std::size_t>(i)] - mean[static_cast<std::size_t>(j)];
        const Eigen::Matrix3d& s = cov[static_cast<std::size_t>(j)];
        const double l =
            std::log(w[static_cast<std::size_t>(j)]) - 0.5 * std::log(s.determinant()) - 0.5 * d.dot(s.ldlt().solve(d));
        resp[static_cast<std::size_t>(i * k + j)] = l;
        mx = std::max(mx, l);
      }
      double sum = 0;  // log-sum-exp
      for (int j = 0; j < k; ++j) sum += std::exp(resp[static_cast<std::size_t>(i * k + j)] - mx);
      for (int j = 0; j < k; ++j)
        resp[static_cast<std::size_t>(i * k + j)] = std::exp(resp[static_cast<std::size_t>(i * k + j)] - mx) / sum;
    }
    for (int j = 0; j < k; ++j) {
      double nj = 0;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i)
        nj += resp[static_cast<std::size_t>(i * k + j)],
            m += resp[static_cast<std::size_t>(i * k + j)] * x[static_cast<std::size_t>(i)];
      if (!(nj > 1e-9)) continue;  // an empty component keeps its place
      m /= nj;
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d d = x[static_cast<std::size_t>(i)] - m;
        s += resp[static_cast<std::size_t>(i * k + j)] * d * d.transpose();
      }
      // A floor of one Lab level per axis keeps a component of equal colours invertible.
      cov[static_cast<std::size_t>(j)] = s / nj + Eigen::Matrix3d::Identity();
      mean[static_cast<std::size_t>(j)] = m;
      w[static_cast<std::size_t>(j)] = nj / n;
    }
  }
  for (int j = 0; j < k; ++j) {
    const Eigen::Matrix3d& s = cov[static_cast<std::size_t>(j)];
    g.push_back({w[static_cast<std::size_t>(j)], mean[static_cast<std::size_t>(j)], s.inverse(),
                 -0.5 * std::log(std::pow(2 * M_PI, 3) * s.determinant())});
  }
  return g;
}

double Appearance::log_density(const std::vector<Gaussian>& g, const Eigen::Vector3d& x) {
  double mx = -std::numeric_limits<double>::infinity();
  std::vector<double> l;
  for (const auto& c : g) {
    const Eigen::Vector3d d = x - c.mean;
    l.push_back(std::log(std::max(c.weight, 1e-12)) + c.log_norm - 0.5 * d.dot(c.inverse * d));
    mx = std::max(mx, l.back());
  }
  double s = 0;
  for (double v : l) s += std::exp(v - mx);
  return mx + std::log(s);
}

Appearance::Appearance(const std::vector<Eigen::Vector3d>& floor, const std::vector<Eigen::Vector3d>& other,
                       int components)
    : floor_(fit(floor, components)), other_(fit(other, components)) {
  if (floor_.empty() || other_.empty()) floor_.clear(), other_.clear();
}

double Appearance::floor_probability(const Eigen::Vector3d& lab) const {
  if (empty()) return 0.5;
  const double a = log_density(floor_, lab), b = log_density(other_, lab);
  // Log domain: 1 / (1 + exp(b - a)), safe at both ends.
  const double d = std::clamp(b - a, -50.0, 50.0);
  return 1 / (1 + std::exp(d));
}

namespace {

// What a superpixel's real samples say: 1 floor (3+ samples, 80 % on it),
// 0 other (20 % or fewer on it; or one or two samples all far off it),
// -1 nothing.
int vote_of(const std::vector<Eigen::Vector3d>& p, const FloorPlane& floor, const LabelOptions& o) {
  if (p.empty()) return -1;
  if (p.size() < 3) {
    // One or two samples far off the floor still say "not floor": car
    // paint and glass, sparse in MVS, would otherwise be missing from the
    // other-colour model, which then cannot tell them from the road.
    bool far = true;
    for (const auto& X : p) far = far && std::abs(floor.signed_distance(X)) > 3 * o.distance * floor.scale;
    return far ? 0 : -1;
  }
  long on = 0;
  for (const auto& X : p) on += std::abs(floor.signed_distance(X)) <= o.distance * floor.scale;
  const double share = static_cast<double>(on) / static_cast<double>(p.size());
  return share >= 0.8 ? 1 : share <= 0.2 ? 0 : -1;
}

// MVS misses the ground where it is textureless, and then around too. A
// connected patch of superpixels it missed, bordered by floor it sampled
// well, is more likely an object on it (a car's paint and glass) than
// ground: each of its superpixels gets the share of its border that is.
std::vector<double> unsampled_patch_shares(const data::SuperpixelView& view,
                                           const std::vector<std::vector<Eigen::Vector3d>>& pts,
                                           const FloorPlane& floor, const LabelOptions& o) {
  const int S = static_cast<int>(view.superpixels.size());
  std::vector<double> share(static_cast<std::size_t>(S), 0.0);
  std::vector<int> seen(static_cast<std::size_t>(S), -1);
  for (int s0 = 0; s0 < S; ++s0) {
    if (!pts[static_cast<std::size_t>(s0)].empty() || seen[static_cast<std::size_t>(s0)] >= 0) continue;
    std::vector<int> patch = {s0};
    int border = 0, floor_border = 0;
    seen[static_cast<std::size_t>(s0)] = s0;
    for (std::size_t k = 0; k < patch.size(); ++k)
      for (int n : view.superpixels[static_cast<std::size_t>(patch[k])].neighbours) {
        if (n < 0 || n >= S) continue;
        int& mark = seen[static_cast<std::size_t>(n)];
        if (pts[static_cast<std::size_t>(n)].empty()) {
          if (mark < 0) mark = s0, patch.push_back(n);
        } else if (mark != s0 + S) {
          mark = s0 + S;  // a border superpixel of this patch, counted once
          ++border;
          floor_border += vote_of(pts[static_cast<std::size_t>(n)], floor, o) == 1;
        }
      }
    const double v = border ? static_cast<double>(floor_border) / border : 0.0;
    for (int m : patch) share[static_cast<std::size_t>(m)] = v;
  }
  return share;
}

}  // namespace

std::vector<int> sample_votes(const data::Camera& camera, const data::DepthSampleView& samples, int superpixels,
                              const FloorPlane& floor, const LabelOptions& o) {
  const auto pts = real_points(camera, samples, superpixels);
  std::vector<int> votes;
  for (const auto& p : pts) votes.push_back(vote_of(p, floor, o));
  return votes;
}

std::vector<std::uint8_t> label_floor(const data::Camera& camera, const data::SuperpixelView& view,
                                      const data::DepthSampleView& samples, const FloorPlane& floor,
                                      const Appearance& appearance, const Scribbles& scribbles, const LabelOptions& o,
                                      const std::vector<double>& consistency) {
  const int S = static_cast<int>(view.superpixels.size());
  std::vector<std::uint8_t> out(static_cast<std::size_t>(S), 0);
  if (!floor.found || S == 0) return out;
  const auto pts = real_points(camera, samples, S);
  depth_errors::PottsMrf mrf;
  mrf.nodes = S;
  mrf.labels = 2;  // 0 other, 1 floor
  mrf.unary.assign(static_cast<std::size_t>(S) * 2, 0.0);
  const double max_angle = o.max_angle * M_PI / 180;
  const std::vector<double> unsampled_share = o.unsampled_weight > 0
                                                  ? unsampled_patch_shares(view, pts, floor, o)
                                                  : std::vector<double>(static_cast<std::size_t>(S), 0.0);
  for (int s = 0; s < S; ++s) {
    const data::Superpixel& sp = view.superpixels[static_cast<std::size_t>(s)];
    double* u = &mrf.unary[static_cast<std::size_t>(s) * 2];
    if (floor_depth(camera, sp.centroid.x(), sp.centroid.y(), floor) < 0) {
      u[1] = depth_errors::kForbidden;  // its ray never meets the floor: sky, or above the horizon
      continue;
    }
    const auto& p = pts[static_cast<std::size_t>(s)];
    if (!p.empty()) {
      double mean = 0;
      for (const auto& X : p) mean += std::abs(floor.signed_distance(X));
      mean /= static_cast<double>(p.size()) * std::max(o.distance * floor.scale, 1e-12);
      double pg = std::exp(-mean * mean);
      if (p.size() >= 3) {
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (const auto& X : p) c += X;
        c /= static_cast<double>(p.size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (const auto& X : p) cov += (X - c) * (X - c).transpose();
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
        if (es.info() == Eigen::Success && es.eigenvalues()(1) > 1e-18) {  // a plane, not a line
          const double angle = std::acos(std::clamp(std::abs(es.eigenvectors().col(0).dot(floor.normal)), 0.0, 1.0));
          pg *= std::exp(-(angle / max_angle) * (angle / max_angle));
        }
      }
      u[1] += o.geometry_weight * (1 - pg);
      u[0] += o.geometry_weight * pg;
    } else if (unsampled_share[static_cast<std::size_t>(s)] > 0) {
      u[1] += o.unsampled_weight * unsampled_share[static_cast<std::size_t>(s)];
    }
    const double pa = appearance.floor_probability(sp.mean_lab);
    u[1] += o.appearance_weight * (1 - pa);
    u[0] += o.appearance_weight * pa;
    if (static_cast<std::size_t>(s) < consistency.size() && consistency[static_cast<std::size_t>(s)] >= 0) {
      const double pc = consistency[static_cast<std::size_t>(s)];
      u[1] += o.photo_weight * (1 - pc);
      u[0] += o.photo_weight * pc;
    }
    if (static_cast<std::size_t>(s) < scribbles.size() && scribbles[static_cast<std::size_t>(s)] >= 0)
      u[scribbles[static_cast<std::size_t>(s)] == 1 ? 0 : 1] = depth_errors::kForbidden;
  }
  for (int s = 0; s < S; ++s)
    for (int n : view.superpixels[static_cast<std::size_t>(s)].neighbours)
      if (n > s && n < S) {
        const double d2 = (view.superpixels[static_cast<std::size_t>(s)].mean_lab -
                           view.superpixels[static_cast<std::size_t>(n)].mean_lab)
                              .squaredNorm();
        mrf.edges.push_back({s, n, o.smoothness * std::exp(-o.gamma_colour * d2)});
      }
  const std::vector<int> l = depth_errors::alpha_expansion(mrf, {}, 5);
  for (int s = 0; s < S; ++s)
    out[static_cast<std::size_t>(s)] = static_cast<std::uint8_t>(l[static_cast<std::size_t>(s)]);
  return out;
}

std::vector<data::DepthSample> floor_samples(const data::Camera& camera, const data::SuperpixelView& view, int id,
                                             const FloorPlane& floor, int count) {
  std::vector<data::DepthSample> out;
  const data::Superpixel& sp = view.superpixels.at(static_cast<std::size_t>(id));
  const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count)))));
  for (int j = 0; j < g && static_cast<int>(out.size()) < count; ++j)
    for (int i = 0; i < g && static_cast<int>(out.size()) < count; ++i) {
      const double x = sp.bbox.x + (i + 0.5) * sp.bbox.width / g, y = sp.bbox.y + (j + 0.5) * sp.bbox.height / g;
      const int px = std::clamp(static_cast<int>(x), 0, view.labels.cols - 1),
                py = std::clamp(static_cast<int>(y), 0, view.labels.rows - 1);
      if (view.labels.at<int>(py, px) != id) continue;
      const double z = floor_depth(camera, px + 0.5, py + 0.5, floor);
      if (!(z > 0)) continue;
      data::DepthSample s;
      s.superpixel = id;
      s.xy = {px + 0.5, py + 0.5};
      s.depth = z;
      out.push_back(s);
    }
  return out;
}

}  // namespace ibrflow::floor
