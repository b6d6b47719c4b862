#include "ibrflow/floor/floor.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace ibrflow::floor {
namespace {

struct Plane {
  Eigen::Vector3d n;
  double d;
};

// Least squares plane through points (already recentred): the normal is the
// smallest singular vector. False when they span no plane.
bool fit_plane(const std::vector<Eigen::Vector3d>& p, const std::vector<std::size_t>& idx, Plane& out) {
  if (idx.size() < 3) return false;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i : idx) c += p[i];
  c /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i : idx) cov += (p[i] - c) * (p[i] - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success || !(es.eigenvalues()(1) > 1e-18)) return false;  // collinear
  out.n = es.eigenvectors().col(0).normalized();
  out.d = -out.n.dot(c);
  return true;
}

}  // namespace

FloorPlane find_floor(const std::vector<Eigen::Vector3d>& points, const std::vector<data::Camera>& cameras,
                      const FloorOptions& o) {
  if (cameras.empty()) throw std::invalid_argument("floor: no cameras");
  FloorPlane f;
  // The cameras' up. Photographers hold cameras level (no roll) but pitch
  // them freely, so the image x axes are horizontal: when they span the
  // horizontal plane (views from several directions), up is orthogonal to
  // all of them. A walk that faces one way leaves that ambiguous; then the
  // mean image -y (image y points down), orthogonal to the x axes, is used.
  Eigen::Vector3d down_y = Eigen::Vector3d::Zero();
  Eigen::Matrix3d xx = Eigen::Matrix3d::Zero();
  for (const auto& c : cameras) {
    const Eigen::Vector3d x = c.R.transpose() * Eigen::Vector3d::UnitX();
    down_y -= c.R.transpose() * Eigen::Vector3d::UnitY();
    xx += x * x.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ex(xx);
  Eigen::Vector3d up = down_y;
  if (ex.info() == Eigen::Success && ex.eigenvalues()(1) > 0.05 * ex.eigenvalues()(2)) {
    up = ex.eigenvectors().col(0);
    if (up.dot(down_y) < 0) up = -up;
  } else if (ex.info() == Eigen::Success) {
    const Eigen::Vector3d x = ex.eigenvectors().col(2);
    up = down_y - down_y.dot(x) * x;
  }
  if (!(up.norm() > 1e-9)) {
    f.why = "the cameras' up directions cancel out";
    return f;
  }
  up.normalize();
  if (points.size() < 3) {
    f.why = std::to_string(points.size()) + " points: too few for a plane";
    return f;
  }
  // Recentre: large coordinates would cost the fit its precision.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  std::vector<Eigen::Vector3d> p(points.size());
  std::vector<double> dist(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) p[i] = points[i] - centre, dist[i] = p[i].norm();
  std::nth_element(dist.begin(), dist.begin() + static_cast<long>(dist.size() / 2), dist.end());
  f.scale = std::max(dist[dist.size() / 2], 1e-9);
  const double tol = o.inlier_distance * f.scale;
  std::vector<Eigen::Vector3d> centres;
  for (const auto& c : cameras) centres.push_back(c.centre() - centre);
  std::mt19937_64 rng(o.seed);
  std::vector<std::size_t> left(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) left[i] = i;
  const long need = std::max<long>(3, static_cast<long>(o.min_inliers * static_cast<double>(p.size())));
  double best_score = -1;
  int tilted = 0, above = 0;
  for (int k = 0; k < o.planes && static_cast<long>(left.size()) >= need; ++k) {
    std::uniform_int_distribution<std::size_t> pick(0, left.size() - 1);
    Plane best{};
    long best_count = -1;
    for (int it = 0; it < o.iterations; ++it) {
      const Eigen::Vector3d &a = p[left[pick(rng)]], &b = p[left[pick(rng)]], &c = p[left[pick(rng)]];
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (!(n.norm() > 1e-12 * f.scale * f.scale)) continue;
      n.normalize();
      const double d = -n.dot(a);
      long count = 0;
      for (std::size_t i : left) count += std::abs(n.dot(p[i]) + d) <= tol;
      if (count > best_count) best_count = count, best = {n, d};
    }
    if (best_count < need) break;
    std::vector<std::size_t> in, out;
    for (std::size_t i : left) (std::abs(best.n.dot(p[i]) + best.d) <= tol ? in : out).push_back(i);
    Plane refined = best;
    if (!fit_plane(p, in, refined)) refined = best;
    left = std::move(out);
    if (refined.n.dot(up) < 0) refined.n = -refined.n, refined.d = -refined.d;
    const double tilt = std::acos(std::clamp(refined.n.dot(up), -1.0, 1.0)) * 180 / M_PI;
    if (tilt > o.max_tilt) {
      ++tilted;
      continue;
    }
    long below = 0;  // cameras on the normal's side
    for (const auto& c : centres) below += refined.n.dot(c) + refined.d > tol;
    if (2 * below <= static_cast<long>(centres.size())) {
      ++above;
      continue;
    }
    if (static_cast<double>(in.size()) > best_score) {
      best_score = static_cast<double>(in.size());
      f.found = true;
      f.normal = refined.n;
      f.offset = refined.d - refined.n.dot(centre);  // back to the scene's frame
      f.tilt_deg = tilt;
      f.inliers = static_cast<long>(in.size());
    }
  }
  if (!f.found)
    f.why = "no plane of " + std::to_string(need) + "+ points within " + std::to_string(o.max_tilt) +
            " degrees of the cameras' up and below them (" + std::to_string(tilted) + " tilted, " +
            std::to_string(above) + " above the cameras)";
  return f;
}

}  // namespace ibrflow::floor
