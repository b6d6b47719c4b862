// The linear SVM and its calibration on data with known answers.
#include "ibrflow/detect_cars/linear_svm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace ibrflow::detect_cars;

TEST(Svm, SeparatesTwoClustersWithTheRightNormal) {
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0.0f, 0.3f);
  std::vector<float> x;
  std::vector<int> y;
  for (int i = 0; i < 400; ++i) {
    const int label = i % 2 ? 1 : -1;
    x.push_back(2.0f * label + n(rng));  // separable along the first axis
    x.push_back(n(rng));
    y.push_back(label);
  }
  SvmOptions o;
  o.C = 1.0;
  const LinearSvm s = train_svm(x, 2, y, o);
  int correct = 0;
  for (int i = 0; i < 400; ++i)
    correct += (s.score(&x[static_cast<std::size_t>(2 * i)]) > 0) == (y[static_cast<std::size_t>(i)] > 0);
  EXPECT_EQ(correct, 400);
  EXPECT_GT(s.w[0], 5 * std::abs(s.w[1]));
  EXPECT_NEAR(s.bias, 0.0, 0.3);
}

TEST(Svm, OneClassOrMismatchedDataIsRefused) {
  EXPECT_THROW(train_svm({1, 2}, 2, {1}, {}), std::invalid_argument);  // one class
  EXPECT_THROW(train_svm({1, 2, 3}, 2, {1, -1}, {}), std::invalid_argument);
  EXPECT_THROW(train_svm({}, 2, {}, {}), std::invalid_argument);
}

TEST(Calibration, RecoversALogisticAndStaysFiniteOnSeparableMargins) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> m;
  std::vector<int> y;
  for (int i = 0; i < 20000; ++i) {
    const double margin = -4 + 8 * u(rng);
    const double p = 1 / (1 + std::exp(-2.0 * margin + 1.0));  // a = -2, b = 1
    m.push_back(margin);
    y.push_back(u(rng) < p ? 1 : -1);
  }
  const Calibration c = calibrate(m, y);
  EXPECT_NEAR(c.a, -2.0, 0.15);
  EXPECT_NEAR(c.b, 1.0, 0.15);
  EXPECT_NEAR(c.probability(0.5), 0.5, 0.03);
  // Perfectly separated: Platt's targets keep the slope finite.
  const Calibration s = calibrate({-3, -2, -1, 1, 2, 3}, {-1, -1, -1, 1, 1, 1});
  EXPECT_TRUE(std::isfinite(s.a) && std::isfinite(s.b));
  EXPECT_LT(s.a, 0);
  EXPECT_GT(s.probability(3), 0.5);
  EXPECT_LT(s.probability(-3), 0.5);
  EXPECT_EQ((Calibration{-1, 0}.probability(-1e6)), 0.0);
  EXPECT_EQ((Calibration{-1, 0}.probability(1e6)), 1.0);
  EXPECT_THROW(calibrate({1}, {1}), std::invalid_argument);
}
