#include "ibrflow/eval/capture_views.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace ibrflow::eval {

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();  // > 0 at the call
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

CaptureAxis capture_axis(const std::vector<Eigen::Vector3d>& c) {
  CaptureAxis a;
  if (c.empty()) {
    a.note = "no training cameras";
    return a;
  }
  if (c.size() == 1) {
    a.note = "one training camera: no capture direction";
    return a;
  }
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v;
    for (const auto& p : c) v.push_back(p[k]);
    a.origin[k] = median(v);
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : c) scatter += (p - a.origin) * (p - a.origin).transpose();
  scatter /= static_cast<double>(c.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter);
  const double spread = std::sqrt(std::max(0.0, es.eigenvalues()[2]));  // ascending order
  if (es.info() != Eigen::Success || !std::isfinite(spread) || spread <= 1e-9 * (a.origin.norm() + 1.0)) {
    a.note = "training camera centres coincide: no capture direction";
    return a;
  }
  a.direction = es.eigenvectors().col(2).normalized();
  a.lo = a.hi = a.direction.dot(c.front() - a.origin);
  for (const auto& p : c) {
    const double s = a.direction.dot(p - a.origin);
    a.lo = std::min(a.lo, s);
    a.hi = std::max(a.hi, s);
  }
  a.valid = a.hi > a.lo;
  if (!a.valid) a.note = "training camera centres coincide along their axis";
  return a;
}

ViewPlacement place_view(const CaptureAxis& a, const std::vector<Eigen::Vector3d>& c, const Eigen::Vector3d& centre) {
  ViewPlacement p;
  if (!a.valid) return p;
  const double s = a.direction.dot(centre - a.origin), extent = a.hi - a.lo;  // extent > 0: valid
  const double margin = 1e-6 * extent;
  for (const auto& t : c) {
    const double st = a.direction.dot(t - a.origin);
    p.before += st < s - margin ? 1 : 0;
    p.after += st > s + margin ? 1 : 0;
  }
  p.interpolated = p.before > 0 && p.after > 0;
  p.position = (s - a.lo) / extent;
  return p;
}

}  // namespace ibrflow::eval
