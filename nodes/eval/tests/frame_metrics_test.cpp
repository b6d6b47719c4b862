#include "ibrflow/eval/frame_metrics.h"

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::eval;

namespace {

// A textured 8-bit BGR image, so SSIM has structure to compare.
cv::Mat textured(int w = 64, int h = 48) {
  cv::Mat m(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<cv::Vec3b>(y, x) = {static_cast<uchar>(40 + (x * 7 + y * 3) % 150), static_cast<uchar>(60 + (x * y) % 120),
                               static_cast<uchar>(30 + ((x / 4 + y / 4) % 2) * 160)};
  return m;
}

cv::Mat left_half_mask(int w, int h, int margin = 0) {
  cv::Mat m = cv::Mat::zeros(h, w, CV_8U);
  m(cv::Rect(0, 0, w / 2 - margin, h)).setTo(255);
  return m;
}

const double kOffsetDb = 20 * std::log10(255.0 / 10.0);

}  // namespace

TEST(FrameMetrics, IdenticalImagesGiveTheCappedPsnrAndSsimOne) {
  const cv::Mat a = textured();
  const cv::Mat full(a.size(), CV_8U, cv::Scalar(255));
  const auto p = masked_psnr(a, a, full);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->capped);
  EXPECT_EQ(p->db, image::kPsnrCapDb);
  EXPECT_EQ(p->mse, 0.0);
  EXPECT_NEAR(*masked_ssim(a, a, full), 1.0, 1e-9);
  EXPECT_NEAR(image::ssim(a, a), 1.0, 1e-9);
}

TEST(FrameMetrics, ConstantOffsetOfTenGreyLevels) {
  const cv::Mat a = textured();
  const cv::Mat b = a + cv::Scalar::all(10);  // no pixel saturates: all values <= 200
  ASSERT_EQ(cv::norm(b - a, cv::NORM_INF), 10.0);
  EXPECT_NEAR(image::psnr(a, b).db, kOffsetDb, 1e-9);
  const cv::Mat full(a.size(), CV_8U, cv::Scalar(255));
  const auto p = masked_psnr(a, b, full);
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->capped);
  EXPECT_NEAR(p->db, kOffsetDb, 1e-9);
  EXPECT_NEAR(p->mse, 100.0, 1e-9);
  // With every pixel covered the masked SSIM is the plain one.
  EXPECT_NEAR(*masked_ssim(a, b, full), image::ssim(a, b), 1e-9);
}

TEST(FrameMetrics, MaskedMetricsIgnoreUncoveredPixels) {
  const cv::Mat a = textured();
  cv::Mat b = a + cv::Scalar::all(10);
  cv::Mat noise(a.rows, a.cols / 2, CV_8UC3);
  cv::randu(noise, 0, 256);
  noise.copyTo(b(cv::Rect(a.cols / 2, 0, a.cols / 2, a.rows)));  // right half: garbage
  const cv::Mat left = left_half_mask(a.cols, a.rows);
  EXPECT_NEAR(masked_psnr(a, b, left)->db, kOffsetDb, 1e-9);
  EXPECT_LT(image::psnr(a, b).db, kOffsetDb - 3);
  EXPECT_DOUBLE_EQ(coverage_fraction(left), 0.5);

  // SSIM: left half identical; 11x11 windows reach 5 px, so a 6 px margin
  // keeps the masked pixels' windows inside the identical half.
  cv::Mat c = a.clone();
  noise.copyTo(c(cv::Rect(a.cols / 2, 0, a.cols / 2, a.rows)));
  EXPECT_NEAR(*masked_ssim(a, c, left_half_mask(a.cols, a.rows, 6)), 1.0, 1e-6);
  EXPECT_LT(image::ssim(a, c), 0.9);
  EXPECT_LT(*masked_ssim(a, c, left_half_mask(a.cols, a.rows, 0)), 1.0);
}

TEST(FrameMetrics, EmptyMaskGivesNoMaskedValueAndZeroCoverage) {
  const cv::Mat a = textured(), b = a + cv::Scalar::all(3);
  const cv::Mat none = cv::Mat::zeros(a.size(), CV_8U);
  EXPECT_FALSE(masked_psnr(a, b, none).has_value());
  EXPECT_FALSE(masked_ssim(a, b, none).has_value());
  EXPECT_EQ(coverage_fraction(none), 0.0);
  EXPECT_EQ(coverage_fraction(cv::Mat()), 0.0);
  EXPECT_FALSE(mean({}).has_value());
  EXPECT_DOUBLE_EQ(*mean({1, 2, 6}), 3.0);
}

TEST(FrameMetrics, MismatchedInputsAreRefused) {
  const cv::Mat a = textured(), small = textured(32, 24);
  const cv::Mat full(a.size(), CV_8U, cv::Scalar(255));
  EXPECT_THROW(masked_psnr(a, small, full), std::invalid_argument);
  EXPECT_THROW(masked_psnr(a, a, cv::Mat(small.size(), CV_8U, cv::Scalar(255))), std::invalid_argument);
  EXPECT_THROW(masked_ssim(a, a, cv::Mat(a.size(), CV_32F, cv::Scalar(1))), std::invalid_argument);
  EXPECT_THROW(depth_error(cv::Mat(4, 4, CV_32F), cv::Mat(4, 5, CV_32F)), std::invalid_argument);
  EXPECT_THROW(error_heat_map(a, a, 0.0), std::invalid_argument);
}

TEST(FrameMetrics, DepthErrorOnPixelsWithBothDepths) {
  cv::Mat truth(2, 4, CV_32F, cv::Scalar(2.0f)), depth(2, 4, CV_32F);
  depth.row(0) = cv::Scalar(2.0f);        // exact
  depth.at<float>(1, 0) = 2.0f * 1.02f;   // 2 %
  depth.at<float>(1, 1) = 2.0f * 1.10f;   // 10 %
  depth.at<float>(1, 2) = 0.0f;           // no render depth
  depth.at<float>(1, 3) = std::nanf("");  // not finite
  truth.at<float>(0, 3) = 0.0f;           // no true surface
  const DepthError e = depth_error(depth, truth);
  EXPECT_EQ(e.pixels, 5u);
  EXPECT_NEAR(*e.mean_abs_rel(), (0.02 + 0.10) / 5, 1e-6);
  EXPECT_NEAR(*e.fraction_within_1pct(), 3.0 / 5, 1e-12);
  EXPECT_NEAR(*e.fraction_within_5pct(), 4.0 / 5, 1e-12);
  DepthError pooled = e;
  pooled.add(depth_error(cv::Mat::zeros(2, 4, CV_32F), truth));  // adds no pixel
  EXPECT_EQ(pooled.pixels, 5u);
  const DepthError none = depth_error(cv::Mat::zeros(2, 2, CV_32F), cv::Mat::zeros(2, 2, CV_32F));
  EXPECT_FALSE(none.mean_abs_rel().has_value());
  EXPECT_FALSE(none.fraction_within_5pct().has_value());
}

// Groups follow the truth's table, not fixed ids: the synthetic street's,
// then a table with other ids for the same names.
TEST(FrameMetrics, MaterialGroupsComeFromTheTruthsTable) {
  const data::MaterialTable street = {{0, "none"},      {1, "facade"},     {2, "ground"}, {3, "vegetation"},
                                      {4, "car_paint"}, {5, "car_window"}, {6, "pillar"}, {7, "car_tyre"}};
  const cv::Mat mat = (cv::Mat_<uchar>(1, 8) << 0, 1, 2, 3, 4, 5, 6, 7);
  std::map<std::string, std::vector<int>> set;
  for (const auto& g : material_groups(street)) {
    const cv::Mat m = material_mask(mat, g);
    for (int x = 0; x < 8; ++x)
      if (m.at<uchar>(0, x)) set[g.name].push_back(x);
  }
  EXPECT_EQ(set["facade"], (std::vector<int>{1}));
  EXPECT_EQ(set["ground"], (std::vector<int>{2}));
  EXPECT_EQ(set["vegetation"], (std::vector<int>{3}));
  EXPECT_EQ(set["car"], (std::vector<int>{4, 5, 7}));  // paint, window, tyre; not the pillar

  const auto other = material_groups({{9, "ground"}, {12, "car_paint"}, {1, "sky"}});
  ASSERT_EQ(other.size(), 4u);
  EXPECT_TRUE(other[0].ids.empty());  // facade: no such material
  EXPECT_EQ(other[2].ids, (std::vector<std::uint8_t>{12}));
  EXPECT_EQ(other[3].ids, (std::vector<std::uint8_t>{9}));
  EXPECT_EQ(cv::countNonZero(material_mask(mat, other[0])), 0);
}

TEST(FrameMetrics, HeatMapUsesAFixedScale) {
  const cv::Mat a(4, 4, CV_8UC3, cv::Scalar(100, 100, 100));
  cv::Mat b = a.clone();
  b.at<cv::Vec3b>(0, 0) = {100, 100, 164};  // 64: the top of the scale
  b.at<cv::Vec3b>(0, 1) = {100, 100, 255};  // beyond: saturates
  b.at<cv::Vec3b>(0, 2) = {132, 100, 100};  // 32 in one channel: mid scale
  const cv::Mat heat = error_heat_map(b, a, 64.0);
  cv::Mat lut_in = (cv::Mat_<uchar>(1, 3) << 0, 255, 128), lut;
  cv::applyColorMap(lut_in, lut, cv::COLORMAP_TURBO);
  EXPECT_EQ(heat.at<cv::Vec3b>(1, 1), lut.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(heat.at<cv::Vec3b>(0, 0), lut.at<cv::Vec3b>(0, 1));
  EXPECT_EQ(heat.at<cv::Vec3b>(0, 1), lut.at<cv::Vec3b>(0, 1));
  EXPECT_EQ(heat.at<cv::Vec3b>(0, 2), lut.at<cv::Vec3b>(0, 2));
}
