// SWARP least squares (Chaurasia et al. 2013, shape-preserving warp):
// E = E_p + lambda_s E_s + Tikhonov.
#include "detail.h"

#include "ibrflow/data/stats.h"

#include <Eigen/SVD>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace ibrflow::warp {

namespace detail {

std::optional<GridLocation> locate_in_grid(const cv::Rect2d& box, int g, Eigen::Vector2d p, bool clamp) {
  const double x1 = box.x + box.width, y1 = box.y + box.height;
  // Rounding in callers' pixel arithmetic must not push border pixels out.
  const double tol = 1e-9 * std::max({1.0, std::abs(x1), std::abs(y1)});
  if (!clamp && (p.x() < box.x - tol || p.x() > x1 + tol || p.y() < box.y - tol || p.y() > y1 + tol))
    return std::nullopt;
  if (!p.allFinite()) return std::nullopt;
  p.x() = std::clamp(p.x(), box.x, x1);
  p.y() = std::clamp(p.y(), box.y, y1);
  const double fx = (p.x() - box.x) / box.width * (g - 1);
  const double fy = (p.y() - box.y) / box.height * (g - 1);
  const int cj = std::clamp(static_cast<int>(std::floor(fx)), 0, g - 2);
  const int ci = std::clamp(static_cast<int>(std::floor(fy)), 0, g - 2);
  const double lx = fx - cj, ly = fy - ci;
  const int i = ci * g + cj;
  GridLocation loc;
  if (lx + ly <= 1) {
    loc.v = {i, i + 1, i + g};
    loc.beta = {1 - lx - ly, lx, ly};
  } else {
    loc.v = {i + 1, i + g + 1, i + g};
    loc.beta = {1 - ly, lx + ly - 1, 1 - lx};
  }
  return loc;
}

}  // namespace detail

namespace {
std::atomic<long> g_factorizations{0};
}  // namespace

long swarp_factorizations() { return g_factorizations.load(); }

namespace {

void check_options(const WarpOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("SWARP options: " + what); };
  if (o.grid < 2 || o.grid > kMaxGrid)
    bad("grid = " + std::to_string(o.grid) + ", must be 2.." + std::to_string(kMaxGrid));
  if (!(o.shape_weight >= 0) || !std::isfinite(o.shape_weight))
    bad("shape_weight = " + std::to_string(o.shape_weight) + ", must be finite and >= 0");
  if (!(o.synthetic_weight >= 0) || !std::isfinite(o.synthetic_weight))
    bad("synthetic_weight = " + std::to_string(o.synthetic_weight) + ", must be finite and >= 0");
  // Without the pull one sample (or collinear ones) leaves M singular.
  if (!(o.regularization > 0) || !std::isfinite(o.regularization))
    bad("regularization = " + std::to_string(o.regularization) + ", must be finite and > 0");
  if (!(o.expand_px >= 0) || !std::isfinite(o.expand_px))
    bad("expand_px = " + std::to_string(o.expand_px) + ", must be finite and >= 0");
  if (!(o.max_area_ratio > 1) || !std::isfinite(o.max_area_ratio))
    bad("max_area_ratio = " + std::to_string(o.max_area_ratio) + ", must be finite and > 1");
  if (!(o.outlier_mad >= 0) || !std::isfinite(o.outlier_mad))
    bad("outlier_mad = " + std::to_string(o.outlier_mad) + ", must be finite and >= 0");
}

void check_camera(const data::Camera& c) {
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) ||
      !std::isfinite(c.cy))
    throw std::invalid_argument("SWARP: camera '" + c.name + "' has bad intrinsics fx=" + std::to_string(c.fx) +
                                " fy=" + std::to_string(c.fy));
}

const Eigen::Matrix2d kR90 = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();

using data::median;

}  // namespace

namespace {

// 1 for the samples the warp uses: within `mad_factor` robust deviations of
// the superpixel's depth model (plane depth at the sample's pixel when the
// plane is valid, else the median depth).
std::vector<char> inlier_samples(const SuperpixelGeometry& sp, const data::Camera& source, double mad_factor) {
  const std::size_t n = sp.samples.size();
  std::vector<char> keep(n, 1);
  if (!(mad_factor > 0) || n < 4) return keep;
  const bool planar = (sp.plane.flags & data::kPlaneValid) && std::abs(sp.plane.d) > 0;
  std::vector<double> z;
  for (const auto& s : sp.samples) z.push_back(s.depth);
  std::vector<double> sorted = z;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(n / 2), sorted.end());
  const double median = sorted[n / 2];
  std::vector<double> res(n);
  for (std::size_t k = 0; k < n; ++k) {
    double model = median;
    if (planar) {
      const Eigen::Vector3d ray = detail::pixel_ray(source, sp.samples[k].xy);
      const double den = sp.plane.n.dot(ray);
      const double t = std::abs(den) > 1e-12 ? -sp.plane.d / den : -1;
      if (t > 0 && std::isfinite(t)) model = t;
    }
    res[k] = std::isfinite(z[k]) ? std::abs(z[k] - model) : std::numeric_limits<double>::infinity();
  }
  std::vector<double> r = res;
  std::nth_element(r.begin(), r.begin() + static_cast<long>(n / 2), r.end());
  // Floor: exact samples (MAD 0) must not make every rounding error an outlier.
  const double scale = std::max(1.4826 * r[n / 2], 1e-3 * std::abs(median));
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k) kept += (keep[k] = res[k] <= mad_factor * scale);
  if (kept < 3) std::fill(keep.begin(), keep.end(), 1);
  return keep;
}

}  // namespace

// A warp that folds a cell over, or scales the superpixel's area far beyond
// what moving its median depth between the cameras explains, comes from
// samples that do not constrain it (a few, nearly collinear, or wrong); it
// would draw huge triangles across the frame, so it is refused.
bool SwarpSystem::plausible(const Eigen::VectorXd& x, const RelativePose& pose, const data::Camera& source,
                            const data::Camera& target) const {
  const int g = grid_;
  auto at = [&](int v) { return Eigen::Vector2d(x(2 * v), x(2 * v + 1)); };
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  double area = 0, rest_area = 0;
  for (int i = 0; i + 1 < g; ++i)
    for (int j = 0; j + 1 < g; ++j) {
      const int v = i * g + j;
      for (const std::array<int, 3> t :
           {std::array<int, 3>{v, v + 1, v + g}, std::array<int, 3>{v + 1, v + g + 1, v + g}}) {
        const double r = cross(rest_[static_cast<std::size_t>(t[1])] - rest_[static_cast<std::size_t>(t[0])],
                               rest_[static_cast<std::size_t>(t[2])] - rest_[static_cast<std::size_t>(t[0])]);
        const double w = cross(at(t[1]) - at(t[0]), at(t[2]) - at(t[0]));
        if (r * w <= 0) return false;  // folded or collapsed
        area += std::abs(w);
        rest_area += std::abs(r);
      }
    }
  const double z = source_median_depth_;
  const Eigen::Vector3d centre = z * detail::pixel_ray(source, {box_.x + box_.width / 2, box_.y + box_.height / 2});
  const Eigen::Vector3d xt = pose.R * centre + pose.t;
  if (!detail::in_front(xt) || !(rest_area > 0)) return false;
  // Area scales with the square of the focal-length-over-depth ratio.
  const double expected =
      std::pow((target.fx * z) / (source.fx * xt.z()), 2) * (target.fy / target.fx) / (source.fy / source.fx);
  const double ratio = area / (rest_area * expected);
  return std::isfinite(ratio) && ratio < options_.max_area_ratio && ratio > 1.0 / options_.max_area_ratio;
}

SwarpSystem::SwarpSystem(const SuperpixelGeometry& sp, const data::Camera& source, const WarpOptions& o, Solver solver)
    : grid_(o.grid), solver_(solver), options_(o) {
  check_options(o);
  check_camera(source);
  if (sp.bbox.width <= 0 || sp.bbox.height <= 0) throw std::invalid_argument("SWARP: empty superpixel bbox");
  const int g = grid_;
  box_ = detail::grown_box(sp.bbox, o.expand_px);
  rest_.reserve(static_cast<std::size_t>(g * g));
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j)
      rest_.emplace_back(box_.x + box_.width * j / (g - 1), box_.y + box_.height * i / (g - 1));

  for (int ci = 0; ci + 1 < g; ++ci)
    for (int cj = 0; cj + 1 < g; ++cj) {
      const int i = ci * g + cj;
      for (const std::array<int, 3> tri :
           {std::array<int, 3>{i, i + 1, i + g}, std::array<int, 3>{i + 1, i + g + 1, i + g}})
        for (int r = 0; r < 3; ++r) {
          ShapeRow row;
          row.v = {tri[static_cast<std::size_t>(r)], tri[static_cast<std::size_t>((r + 1) % 3)],
                   tri[static_cast<std::size_t>((r + 2) % 3)]};
          const Eigen::Vector2d& a = rest_[static_cast<std::size_t>(row.v[0])];
          const Eigen::Vector2d& b = rest_[static_cast<std::size_t>(row.v[1])];
          const Eigen::Vector2d& c = rest_[static_cast<std::size_t>(row.v[2])];
          const Eigen::Vector2d e = c - b;
          const double e2 = e.squaredNorm();  // > 0: cells have positive size
          row.u = (a - b).dot(e) / e2;
          row.v_perp = (a - b).dot(kR90 * e) / e2;
          shape_.push_back(row);
        }
    }

  const std::vector<char> keep = inlier_samples(sp, source, o.outlier_mad);
  for (std::size_t k = 0; k < sp.samples.size(); ++k) {
    if (!keep[k]) continue;
    const data::DepthSample& s = sp.samples[k];
    double w = s.weight;
    if (s.flags & data::kSampleSynthetic) w *= o.synthetic_weight;
    if (!s.xy.allFinite() || !std::isfinite(s.depth) || !(s.depth > 0) || !std::isfinite(w) || !(w > 0)) continue;
    const auto loc = detail::locate_in_grid(box_, g, s.xy, true);
    if (!loc) continue;
    constraints_.push_back({s.xy, s.depth, w, loc->v, loc->beta});
  }
  valid_ = !constraints_.empty();
  if (valid_) {
    std::vector<double> zs;
    for (const Constraint& c : constraints_) zs.push_back(c.depth);
    source_median_depth_ = median(std::move(zs));
  }
  if (!valid_ || solver_ != Solver::Prefactored) return;
  double total = 0;
  for (const Constraint& c : constraints_) total += c.weight;
  normal_ = assemble(std::vector<char>(constraints_.size(), 1), o.regularization * total);
  ldlt_.compute(normal_);
  ++g_factorizations;
  valid_ = ldlt_.info() == Eigen::Success && ldlt_.isPositive();
}

Eigen::MatrixXd SwarpSystem::assemble(const std::vector<char>& use, double pull) const {
  const int n = 2 * grid_ * grid_;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 0; k < constraints_.size(); ++k) {
    if (!use[k]) continue;
    const Constraint& c = constraints_[k];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const double w = c.weight * c.beta[a] * c.beta[b];
        const int ra = 2 * c.v[static_cast<std::size_t>(a)];
        const int rb = 2 * c.v[static_cast<std::size_t>(b)];
        M(ra, rb) += w;
        M(ra + 1, rb + 1) += w;
      }
  }
  const double ls = options_.shape_weight;
  if (ls > 0) {
    for (const ShapeRow& row : shape_) {
      // Residual = A_a v'_a + A_b v'_b + A_c v'_c with 2x2 blocks.
      const std::array<Eigen::Matrix2d, 3> A = {Eigen::Matrix2d::Identity(),
                                                (-(1 - row.u) * Eigen::Matrix2d::Identity() + row.v_perp * kR90).eval(),
                                                (-row.u * Eigen::Matrix2d::Identity() - row.v_perp * kR90).eval()};
      for (std::size_t p = 0; p < 3; ++p)
        for (std::size_t q = 0; q < 3; ++q) M.block<2, 2>(2 * row.v[p], 2 * row.v[q]) += ls * A[p].transpose() * A[q];
    }
  }
  M.diagonal().array() += pull;
  return M;
}

bool SwarpSystem::solve(const data::Camera& source, const data::Camera& target, std::vector<Eigen::Vector2d>& warped,
                        double& depth) const {
  Eigen::Vector3d inverse_depth;
  return solve(source, target, warped, depth, inverse_depth);
}

bool SwarpSystem::solve(const data::Camera& source, const data::Camera& target, std::vector<Eigen::Vector2d>& warped,
                        double& depth, Eigen::Vector3d& inverse_depth) const {
  if (!valid_) return false;
  const RelativePose pose = relative_pose(source, target);
  const std::size_t count = constraints_.size();
  std::vector<char> front(count, 0);
  std::vector<Eigen::Vector2d> y(count);
  std::vector<double> depths;
  depths.reserve(count);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();  // inverse-depth fit, normal equations
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double total = 0;
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const Constraint& c = constraints_[k];
    const Eigen::Vector3d xt = pose.R * (c.depth * detail::pixel_ray(source, c.xy)) + pose.t;
    if (!detail::in_front(xt)) continue;
    y[k] = target.project_camera(xt);
    if (!y[k].allFinite()) continue;
    front[k] = 1;
    depths.push_back(xt.z());
    const Eigen::Vector3d row(y[k].x(), y[k].y(), 1.0);
    A += c.weight * row * row.transpose();
    b += c.weight * row / xt.z();
    total += c.weight;
    shift += c.weight * (y[k] - c.xy);
  }
  if (depths.empty() || 2 * depths.size() < count) return false;
  shift /= total;
  const int n = 2 * grid_ * grid_;
  const double pull = options_.regularization * total;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < count; ++k) {
    if (!front[k]) continue;
    const Constraint& c = constraints_[k];
    for (int a = 0; a < 3; ++a) rhs.segment<2>(2 * c.v[static_cast<std::size_t>(a)]) += c.weight * c.beta[a] * y[k];
  }
  for (int v = 0; v < grid_ * grid_; ++v) rhs.segment<2>(2 * v) += pull * (rest_[static_cast<std::size_t>(v)] + shift);

  Eigen::VectorXd x;
  if (solver_ == Solver::Prefactored && depths.size() == count) {
    x = ldlt_.solve(rhs);
  } else {
    // per_frame always; prefactored when samples behind the target drop out
    // of E_p, so both solvers minimise the same energy.
    const Eigen::LDLT<Eigen::MatrixXd> f(assemble(front, pull));
    ++g_factorizations;
    if (f.info() != Eigen::Success) return false;
    x = f.solve(rhs);
  }
  if (!x.allFinite()) return false;
  if (!plausible(x, pose, source, target)) return false;
  const std::size_t used = depths.size();
  depth = median(std::move(depths));
  if (!std::isfinite(depth) || !(depth > 0)) return false;
  warped.resize(static_cast<std::size_t>(grid_ * grid_));
  for (int v = 0; v < grid_ * grid_; ++v) warped[static_cast<std::size_t>(v)] = x.segment<2>(2 * v);
  inverse_depth = Eigen::Vector3d(0, 0, 1.0 / depth);
  if (used >= 3) {
    // Pixel coordinates are ~1e3 and the constant 1: scale the columns so the
    // conditioning test means something.
    const double s = std::max(1.0, std::max(target.width, target.height) * 1.0);
    const Eigen::Vector3d D(1.0 / s, 1.0 / s, 1.0);
    const Eigen::Matrix3d As = D.asDiagonal() * A * D.asDiagonal();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(As, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const auto sv = svd.singularValues();
    if (sv(0) > 0 && sv(2) > 1e-9 * sv(0)) {
      const Eigen::Vector3d fit = D.asDiagonal() * svd.solve(D.asDiagonal() * b);
      // Kept only when it stays in front and near the median over the mesh;
      // extrapolating a noisy fit to the box corners must not fling them.
      bool ok = fit.allFinite();
      for (const auto& w : warped) {
        const double inv = fit.dot(Eigen::Vector3d(w.x(), w.y(), 1.0));
        ok = ok && inv > 0.5 / depth && inv < 2.0 / depth;
      }
      if (ok) inverse_depth = fit;
    }
  }
  return true;
}

}  // namespace ibrflow::warp
