#include "ibrflow/select_bayes/likelihood.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ibrflow::select_bayes {

double log_gaussian(double x, double sigma) {
  if (!(sigma > 0) || !std::isfinite(sigma))
    throw std::invalid_argument("log_gaussian: sigma must be finite and > 0, got " + std::to_string(sigma));
  if (std::isnan(x)) return kNegInf;
  // x / sigma first: x^2 / sigma^2 overflows for sigma -> 0 long before the ratio does.
  const double z = x / sigma;
  return -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2 * std::numbers::pi);
}

namespace {

// e * log(r) with the convention 0 * log(0) = 0.
double weighted_log(double e, double r) {
  if (e == 0) return 0;
  return r > 0 ? e * std::log(r) : kNegInf;
}

}  // namespace

double log_beta_pdf(double r, double alpha, double beta) {
  if (!(alpha >= 1) || !(beta >= 1) || !std::isfinite(alpha) || !std::isfinite(beta))
    throw std::invalid_argument("log_beta_pdf: alpha and beta must be finite and >= 1, got " + std::to_string(alpha) +
                                ", " + std::to_string(beta));
  if (std::isnan(r)) return kNegInf;
  r = std::clamp(r, 0.0, 1.0);
  const double log_norm = std::lgamma(alpha + beta) - std::lgamma(alpha) - std::lgamma(beta);
  return log_norm + weighted_log(alpha - 1, r) + weighted_log(beta - 1, 1 - r);
}

double log_sum_exp(std::span<const double> v) {
  double m = kNegInf;
  for (double x : v) m = std::max(m, x);
  if (m == kNegInf) return kNegInf;
  if (m == std::numeric_limits<double>::infinity()) return m;
  double s = 0;
  for (double x : v) s += std::exp(x - m);  // x - m <= 0; -inf - m = -inf -> 0
  return m + std::log(s);
}

Planarity planarity(std::span<const Eigen::Vector3d> points) {
  Planarity p;
  if (points.size() < 3) return p;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : points) mean += x;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : points) cov += (x - mean) * (x - mean).transpose();
  cov /= static_cast<double>(points.size());
  if (!cov.allFinite()) return p;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0);  // ascending; rounding can dip below 0
  p.valid = true;
  p.weights = Eigen::Vector3d(ev(2), ev(1), ev(0));
  // Relative floor: eigenvalues this far below w1 are rounding, not shape.
  const double floor = 1e-14 * p.weights(0);
  p.r21 = p.weights(0) > 0 ? p.weights(1) / p.weights(0) : 0.0;
  p.r32 = p.weights(1) > floor && p.weights(1) > 0 ? p.weights(2) / p.weights(1) : 0.0;
  return p;
}

double log_plan_prior(const Planarity& p, const BetaPrior& prior) {
  if (!p.valid) return 0;
  const double a = log_beta_pdf(p.r21, prior.alpha1, prior.beta1);
  const double b = log_beta_pdf(p.r32, prior.alpha2, prior.beta2);
  return (a == kNegInf || b == kNegInf) ? kNegInf : a + b;
}

Posterior map_label(const std::array<double, 3>& log_posterior) {
  Posterior out;
  double best = kNegInf;
  for (int l = 0; l < 3; ++l) {
    const double v = log_posterior[static_cast<std::size_t>(l)];
    if (std::isnan(v)) throw std::invalid_argument("map_label: NaN log posterior for label " + std::to_string(l));
    if (v > best) best = v, out.label = l;  // strict: a tie keeps the cheaper label
  }
  if (out.label < 0) return out;
  const double z = log_sum_exp(log_posterior);
  out.probability = std::isinf(best) ? 1.0 : std::exp(best - z);
  return out;
}

}  // namespace ibrflow::select_bayes
