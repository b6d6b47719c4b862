// The probability pieces of the Bayesian labelling (thesis §3.4.2), all in
// the log domain: a product over tens of views and hundreds of samples
// underflows long before it means anything.
//
// -inf stands for "probability 0" (an impossible label); every function here
// returns -inf rather than NaN for it and never exponentiates a sum.
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <span>

namespace ibrflow::select_bayes {

inline constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// log N_sigma(x) for a zero-mean 1-D Gaussian, normalisation included: the
// constant -log(sigma sqrt(2 pi)) is what makes a smaller sigma win when both
// errors are small (§3.4.2.4). Throws std::invalid_argument unless sigma is
// finite and > 0.
double log_gaussian(double x, double sigma);

// log of the Beta(alpha, beta) density at r, r clamped to [0, 1]. alpha,
// beta >= 1 (throws otherwise: below 1 the density is unbounded at the ends);
// a factor whose exponent is 0 is 1 even at r = 0 or 1, so r = 0 with
// alpha = 1 is finite and r = 0 with alpha > 1 is -inf, never NaN.
double log_beta_pdf(double r, double alpha, double beta);

// log(sum exp(v)) over finite and -inf entries; -inf when all are -inf.
double log_sum_exp(std::span<const double> v);

// Planarity of 3-D points from PCA (§3.4.2.3): the eigenvalues of their
// covariance, w1 >= w2 >= w3 (variances along the principal axes), and the
// two ratios the Beta prior is defined on. `valid` is false with fewer than
// 3 points. A zero w1 (all points equal) or w2 (collinear) gives ratio 0 for
// the ratio it divides: a point or a line is as far from a plane as it gets.
struct Planarity {
  bool valid = false;
  Eigen::Vector3d weights = Eigen::Vector3d::Zero();  // w1, w2, w3
  double r21 = 0;                                     // w2 / w1
  double r32 = 0;                                     // w3 / w2
};
Planarity planarity(std::span<const Eigen::Vector3d> points);

// Eq. 3.16: log B(a1, b1)(w2/w1) + log B(a2, b2)(w3/w2). With fewer than 3
// points planarity cannot be judged and the prior is left uniform (0).
struct BetaPrior {
  double alpha1 = 2.0, beta1 = 1.0;  // favours w2/w1 near 1 (not a line)
  double alpha2 = 1.0, beta2 = 5.0;  // favours w3/w2 near 0 (flat)
};
double log_plan_prior(const Planarity& p, const BetaPrior& prior);

// The posterior over the three labels from their unnormalised log
// posteriors (-inf = impossible): the MAP label (ties go to the lower
// index, i.e. the cheaper method FPLAN < PLAN < SWARP) and its probability
// normalised by log-sum-exp. label = -1 and probability 0 when every label
// is impossible.
struct Posterior {
  int label = -1;
  double probability = 0;
};
Posterior map_label(const std::array<double, 3>& log_posterior);

}  // namespace ibrflow::select_bayes
