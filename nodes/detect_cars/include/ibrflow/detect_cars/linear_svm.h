// A linear SVM (L2-regularised, hinge loss) by dual coordinate descent
// (Hsieh et al. 2008, the LIBLINEAR solver), and a logistic calibration of
// its margins (Platt 1999) so components with different filters give
// comparable scores.
#pragma once

#include <cstdint>
#include <vector>

namespace ibrflow::detect_cars {

struct SvmOptions {
  double C = 0.01;               // penalty of a margin violation (per sample)
  double positive_weight = 1.0;  // C of positives is C * this (few positives, many negatives)
  int max_epochs = 50;
  double tolerance = 1e-3;  // stop when the projected gradient's spread is below this
  std::uint32_t seed = 1;   // order of the coordinate passes
};

struct LinearSvm {
  std::vector<float> w;
  double bias = 0;
  int epochs = 0;
  double score(const float* x) const;
};

// Rows of `x` (n x d, row-major) labelled +1 / -1 in `y`. The bias is an
// extra constant feature (value 1), regularised like the weights. Throws
// std::invalid_argument for empty data, mismatched sizes or one class only.
LinearSvm train_svm(const std::vector<float>& x, int d, const std::vector<int>& y, const SvmOptions& o = {});

// P(object | margin) = 1 / (1 + exp(a * margin + b)), fitted by Newton's
// method on the log-likelihood with Platt's target smoothing; a < 0.
struct Calibration {
  double a = -1, b = 0;
  double probability(double margin) const;
};
Calibration calibrate(const std::vector<double>& margins, const std::vector<int>& y);

}  // namespace ibrflow::detect_cars
