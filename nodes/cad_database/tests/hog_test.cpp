// HOG cells: what a gradient votes for, shift by a cell, flat images.
#include "ibrflow/cad_database/hog.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <numeric>

using namespace ibrflow::cad_database;

namespace {
double cell_energy(const HogMap& m, int r, int c) {
  double s = 0;
  for (int k = 0; k < kHogDims; ++k) s += m.at(r, c)[k];
  return s;
}
}  // namespace

TEST(Hog, FlatImageHasNoGradientAnywhere) {
  const HogMap m = hog(cv::Mat(64, 48, CV_8UC3, cv::Scalar(90, 120, 200)));
  EXPECT_EQ(m.rows, 8);
  EXPECT_EQ(m.cols, 6);
  for (float v : m.data) ASSERT_EQ(v, 0.0f);
}

TEST(Hog, VerticalEdgeVotesForHorizontalGradientsOnly) {
  cv::Mat img(64, 64, CV_8U, cv::Scalar(0));
  img.colRange(32, 64).setTo(200);
  const HogMap m = hog(img);
  // Gradient angle 0: bins 8 (170 deg) and 0 (10 deg) share the vote.
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c)
      for (int n = 0; n < 4; ++n)
        for (int b = 1; b < kHogBins - 1; ++b) ASSERT_EQ(m.at(r, c)[n * kHogBins + b], 0.0f) << r << "," << c;
  EXPECT_GT(cell_energy(m, 4, 3), 0.0);
  EXPECT_GT(cell_energy(m, 4, 4), 0.0);
  EXPECT_EQ(cell_energy(m, 4, 0), 0.0);
  EXPECT_EQ(cell_energy(m, 4, 7), 0.0);
}

TEST(Hog, ShiftByOneCellShiftsTheMap) {
  cv::Mat img(80, 80, CV_8U);
  cv::RNG rng(3);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, {0, 0}, 2.0);
  const cv::Mat shifted = img(cv::Rect(8, 0, 72, 80)).clone();
  const HogMap a = hog(img), b = hog(shifted);
  ASSERT_EQ(b.cols, a.cols - 1);
  // Away from the borders (where clamped blocks differ) the cells agree.
  for (int r = 2; r < a.rows - 2; ++r)
    for (int c = 2; c < b.cols - 2; ++c)
      for (int k = 0; k < kHogDims; ++k) ASSERT_NEAR(a.at(r, c + 1)[k], b.at(r, c)[k], 1e-4) << r << "," << c;
}

TEST(Hog, TinyImagesAndWindowsOutsideTheMapAreEmptyNotACrash) {
  const HogMap m = hog(cv::Mat(5, 5, CV_8U, cv::Scalar(3)));
  EXPECT_EQ(m.rows, 0);
  const auto w = hog_window(m, -3, -3, 2, 2);
  EXPECT_EQ(w.size(), 2u * 2u * kHogDims);
  EXPECT_EQ(std::accumulate(w.begin(), w.end(), 0.0), 0.0);
  std::vector<float> z(10, 0.0f);
  normalise_l2(z);
  for (float v : z) EXPECT_EQ(v, 0.0f);
  EXPECT_THROW(hog(cv::Mat(8, 8, CV_32F)), std::invalid_argument);
}
