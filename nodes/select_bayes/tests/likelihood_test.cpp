// The log-domain pieces: Gaussian and Beta densities, log-sum-exp, PCA
// planarity, the PLAN prior and the MAP decision.
#include "ibrflow/select_bayes/likelihood.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

using namespace ibrflow::select_bayes;

TEST(Likelihood, GaussianMatchesTheDensityWithItsNormalisation) {
  for (double sigma : {0.5, 1.0, 300.0})
    for (double x : {0.0, 0.3, 2.0, 1000.0}) {
      const double pdf = std::exp(-x * x / (2 * sigma * sigma)) / (sigma * std::sqrt(2 * std::numbers::pi));
      if (pdf > 1e-300) {
        EXPECT_NEAR(log_gaussian(x, sigma), std::log(pdf), 1e-9) << x << " " << sigma;
      }
    }
  // The smaller sigma wins at a small error and loses at a large one.
  EXPECT_GT(log_gaussian(10, 300), log_gaussian(10, 600));
  EXPECT_LT(log_gaussian(2000, 300), log_gaussian(2000, 600));
}

TEST(Likelihood, GaussianStaysFiniteAtExtremeSigmas) {
  for (double sigma : {1e-12, 1e12})
    for (double x : {0.0, 1e-6, 1.0, 65025.0}) {
      const double v = log_gaussian(x, sigma);
      EXPECT_TRUE(std::isfinite(v)) << x << " " << sigma;
    }
  EXPECT_THROW(log_gaussian(1, 0), std::invalid_argument);
  EXPECT_THROW(log_gaussian(1, -1), std::invalid_argument);
  EXPECT_THROW(log_gaussian(1, std::nan("")), std::invalid_argument);
  EXPECT_THROW(log_gaussian(1, INFINITY), std::invalid_argument);
  EXPECT_EQ(log_gaussian(std::nan(""), 1), kNegInf);
}

TEST(Likelihood, BetaDensityIntegratesToOneAndHandlesItsEnds) {
  for (auto [a, b] : {std::pair{2.0, 1.0}, {1.0, 5.0}, {3.0, 4.0}, {1.0, 1.0}}) {
    double integral = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) integral += std::exp(log_beta_pdf((i + 0.5) / n, a, b)) / n;
    EXPECT_NEAR(integral, 1.0, 1e-4) << a << " " << b;
  }
  EXPECT_NEAR(log_beta_pdf(0.0, 1.0, 5.0), std::log(5.0), 1e-12);  // 0 * log 0 = 0
  EXPECT_NEAR(log_beta_pdf(1.0, 2.0, 1.0), std::log(2.0), 1e-12);
  EXPECT_EQ(log_beta_pdf(0.0, 2.0, 1.0), kNegInf);
  EXPECT_EQ(log_beta_pdf(1.0, 1.0, 5.0), kNegInf);
  EXPECT_NEAR(log_beta_pdf(-3.0, 1.0, 5.0), std::log(5.0), 1e-12);  // clamped
  EXPECT_THROW(log_beta_pdf(0.5, 0.5, 1.0), std::invalid_argument);
}

TEST(Likelihood, LogSumExpIsStableAndKeepsMinusInfinity) {
  const std::vector<double> big{-1e300, -1e300};
  EXPECT_DOUBLE_EQ(log_sum_exp(big), -1e300 + std::log(2.0));
  const std::vector<double> mixed{kNegInf, 1000.0, 1000.0};
  EXPECT_NEAR(log_sum_exp(mixed), 1000 + std::log(2.0), 1e-9);
  const std::vector<double> none{kNegInf, kNegInf};
  EXPECT_EQ(log_sum_exp(none), kNegInf);
  EXPECT_EQ(log_sum_exp(std::vector<double>{}), kNegInf);
}

TEST(Likelihood, PlanarityOfAPlaneALineAndTooFewPoints) {
  std::vector<Eigen::Vector3d> plane, line;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) plane.emplace_back(i * 0.1, j * 0.1, 3.0 + 0.2 * i * 0.1);
  for (int i = 0; i < 6; ++i) line.emplace_back(i, 2.0 * i, 0.5 * i);
  const Planarity p = planarity(plane);
  ASSERT_TRUE(p.valid);
  EXPECT_GT(p.r21, 0.3);
  EXPECT_LT(p.r32, 1e-12);
  const Planarity l = planarity(line);
  ASSERT_TRUE(l.valid);
  EXPECT_LT(l.r21, 1e-12);
  EXPECT_EQ(l.r32, 0.0);
  const std::vector<Eigen::Vector3d> same(4, Eigen::Vector3d(1, 2, 3));
  const Planarity s = planarity(same);
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.r21, 0.0);
  EXPECT_FALSE(planarity(std::vector<Eigen::Vector3d>(plane.begin(), plane.begin() + 2)).valid);
}

TEST(Likelihood, PlanPriorFavoursPlanesAndRulesOutLines) {
  const BetaPrior b;  // Beta(2, 1) on w2/w1, Beta(1, 5) on w3/w2
  Planarity flat;
  flat.valid = true, flat.r21 = 0.5, flat.r32 = 0.0;
  EXPECT_NEAR(log_plan_prior(flat, b), std::log(2 * 0.5) + std::log(5.0), 1e-12);
  Planarity thick = flat;
  thick.r32 = 0.8;
  EXPECT_LT(log_plan_prior(thick, b), log_plan_prior(flat, b));
  Planarity line = flat;
  line.r21 = 0;
  EXPECT_EQ(log_plan_prior(line, b), kNegInf);
  EXPECT_EQ(log_plan_prior(Planarity{}, b), 0.0);  // < 3 points: uniform
}

TEST(Likelihood, MapLabelBreaksTiesTowardsTheCheaperMethod) {
  Posterior p = map_label({-5.0, -5.0, -5.0});
  EXPECT_EQ(p.label, 0);
  EXPECT_NEAR(p.probability, 1.0 / 3, 1e-12);
  p = map_label({kNegInf, -2.0, -2.0});
  EXPECT_EQ(p.label, 1);
  EXPECT_NEAR(p.probability, 0.5, 1e-12);
  p = map_label({-1e5, kNegInf, -1.0});
  EXPECT_EQ(p.label, 2);
  EXPECT_DOUBLE_EQ(p.probability, 1.0);
  p = map_label({kNegInf, kNegInf, kNegInf});
  EXPECT_EQ(p.label, -1);
  EXPECT_EQ(p.probability, 0.0);
  EXPECT_THROW(map_label({std::nan(""), 0.0, 0.0}), std::invalid_argument);
}
