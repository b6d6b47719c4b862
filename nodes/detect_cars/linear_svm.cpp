#include "ibrflow/detect_cars/linear_svm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

namespace ibrflow::detect_cars {

double LinearSvm::score(const float* x) const {
  double s = bias;
  for (std::size_t k = 0; k < w.size(); ++k) s += double(w[k]) * x[k];
  return s;
}

LinearSvm train_svm(const std::vector<float>& x, int d, const std::vector<int>& y, const SvmOptions& o) {
  const std::size_t n = y.size();
  if (d <= 0 || n == 0 || x.size() != n * static_cast<std::size_t>(d))
    throw std::invalid_argument("svm: samples and labels do not match");
  const bool pos = std::any_of(y.begin(), y.end(), [](int v) { return v > 0; });
  const bool neg = std::any_of(y.begin(), y.end(), [](int v) { return v <= 0; });
  if (!pos || !neg) throw std::invalid_argument("svm: both positive and negative samples are needed");
  if (!(o.C > 0)) throw std::invalid_argument("svm: C must be > 0");
  std::vector<double> w(static_cast<std::size_t>(d) + 1, 0.0);  // last: bias
  std::vector<double> alpha(n, 0.0), qii(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* xi = x.data() + i * d;
    double s = 1.0;  // the bias feature
    for (int k = 0; k < d; ++k) s += double(xi[k]) * xi[k];
    qii[i] = s;
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(o.seed);
  LinearSvm out;
  for (int epoch = 0; epoch < o.max_epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    double pg_max = -std::numeric_limits<double>::infinity(), pg_min = std::numeric_limits<double>::infinity();
    for (std::size_t i : order) {
      const float* xi = x.data() + i * d;
      const double yi = y[i] > 0 ? 1.0 : -1.0;
      const double Ci = o.C * (y[i] > 0 ? o.positive_weight : 1.0);
      double wx = w[static_cast<std::size_t>(d)];
      for (int k = 0; k < d; ++k) wx += w[static_cast<std::size_t>(k)] * xi[k];
      const double g = yi * wx - 1.0;
      double pg = g;
      if (alpha[i] == 0)
        pg = std::min(g, 0.0);
      else if (alpha[i] == Ci)
        pg = std::max(g, 0.0);
      pg_max = std::max(pg_max, pg);
      pg_min = std::min(pg_min, pg);
      if (std::abs(pg) < 1e-12) continue;
      const double old = alpha[i];
      alpha[i] = std::clamp(old - g / qii[i], 0.0, Ci);
      const double step = (alpha[i] - old) * yi;
      if (step == 0) continue;
      for (int k = 0; k < d; ++k) w[static_cast<std::size_t>(k)] += step * xi[k];
      w[static_cast<std::size_t>(d)] += step;
    }
    out.epochs = epoch + 1;
    if (pg_max - pg_min < o.tolerance) break;
  }
  out.w.assign(w.begin(), w.end() - 1);
  out.bias = w.back();
  return out;
}

double Calibration::probability(double margin) const {
  const double t = a * margin + b;
  // Stable for large |t| either way.
  return t >= 0 ? std::exp(-t) / (1.0 + std::exp(-t)) : 1.0 / (1.0 + std::exp(t));
}

Calibration calibrate(const std::vector<double>& m, const std::vector<int>& y) {
  if (m.size() != y.size() || m.empty()) throw std::invalid_argument("calibration: margins and labels do not match");
  double np = 0, nn = 0;
  for (int v : y) (v > 0 ? np : nn) += 1;
  if (np == 0 || nn == 0) throw std::invalid_argument("calibration: both classes are needed");
  // Platt's smoothed targets keep the fit finite when the classes separate.
  const double tp = (np + 1) / (np + 2), tn = 1 / (nn + 2);
  Calibration c;
  c.a = 0;
  c.b = std::log((nn + 1) / (np + 1));
  const auto nll = [&](double a, double b) {
    double f = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const double t = y[i] > 0 ? tp : tn, z = a * m[i] + b;
      // -log p = log(1 + e^z) when the target is 1 (p = 1 / (1 + e^z)).
      const double log1pexp = z > 0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
      f += t * log1pexp + (1 - t) * (log1pexp - z);
    }
    return f;
  };
  double f = nll(c.a, c.b);
  for (int it = 0; it < 100; ++it) {
    double g1 = 0, g2 = 0, h11 = 1e-12, h22 = 1e-12, h21 = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const double t = y[i] > 0 ? tp : tn, z = c.a * m[i] + c.b;
      const double p = z >= 0 ? std::exp(-z) / (1 + std::exp(-z)) : 1 / (1 + std::exp(z));  // P(object)
      const double d1 = t - p, d2 = p * (1 - p);
      g1 += m[i] * d1;
      g2 += d1;
      h11 += m[i] * m[i] * d2;
      h22 += d2;
      h21 += m[i] * d2;
    }
    if (std::abs(g1) < 1e-7 && std::abs(g2) < 1e-7) break;
    const double det = h11 * h22 - h21 * h21;
    if (!(std::abs(det) > 0)) break;
    const double da = -(h22 * g1 - h21 * g2) / det, db = -(-h21 * g1 + h11 * g2) / det;
    double step = 1;
    while (step > 1e-8) {
      const double fa = nll(c.a + step * da, c.b + step * db);
      if (fa < f + 1e-4 * step * (g1 * da + g2 * db)) {
        c.a += step * da, c.b += step * db, f = fa;
        break;
      }
      step *= 0.5;
    }
    if (step <= 1e-8) break;
  }
  return c;
}

}  // namespace ibrflow::detect_cars
