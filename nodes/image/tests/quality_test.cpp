#include "ibrflow/image/quality.h"

#include "ibrflow/image/filters.h"
#include "ibrflow/image/pattern.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow::image;

namespace {

cv::Mat scene() {
  PatternSpec s;
  s.count = 1;
  s.width = 80;
  s.height = 60;
  return render_pattern(s)[0];
}

}  // namespace

TEST(Psnr, ConstantOffsetOfTenOn8Bit) {
  const cv::Mat a(16, 16, CV_8UC3, cv::Scalar(100, 50, 20));
  const cv::Mat b(16, 16, CV_8UC3, cv::Scalar(110, 60, 30));
  const Psnr p = psnr(a, b);
  EXPECT_DOUBLE_EQ(p.mse, 100.0);
  EXPECT_NEAR(p.db, 10.0 * std::log10(255.0 * 255.0 / 100.0), 1e-12);
  EXPECT_FALSE(p.capped);
}

TEST(Psnr, UsesThe16BitPeak) {
  const cv::Mat a(8, 8, CV_16UC1, cv::Scalar(1000));
  const cv::Mat b(8, 8, CV_16UC1, cv::Scalar(1256));
  EXPECT_NEAR(psnr(a, b).db, 10.0 * std::log10(65535.0 * 65535.0 / (256.0 * 256.0)), 1e-9);
}

TEST(Psnr, IdenticalImagesAreCappedNotInfinite) {
  const cv::Mat a = scene();
  const Psnr p = psnr(a, a.clone());
  EXPECT_EQ(p.mse, 0.0);
  EXPECT_EQ(p.db, kPsnrCapDb);
  EXPECT_TRUE(p.capped);
  EXPECT_TRUE(std::isfinite(p.db));
}

TEST(Psnr, RefusesMismatchedImages) {
  const cv::Mat a(8, 8, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(psnr(a, cv::Mat(8, 9, CV_8UC3, cv::Scalar::all(0))), std::invalid_argument);
  EXPECT_THROW(psnr(a, cv::Mat(8, 8, CV_8UC1, cv::Scalar::all(0))), std::invalid_argument);
  EXPECT_THROW(psnr(cv::Mat(8, 8, CV_32FC1, cv::Scalar::all(0)), cv::Mat(8, 8, CV_32FC1, cv::Scalar::all(0))),
               std::invalid_argument);
  EXPECT_THROW(ssim(a, cv::Mat()), std::invalid_argument);
}

TEST(Ssim, IdenticalIsOneAndBlurLowersIt) {
  const cv::Mat a = scene();
  EXPECT_NEAR(ssim(a, a.clone()), 1.0, 1e-9);
  const double light = ssim(a, gaussian_blur(a, 1.0));
  const double heavy = ssim(a, gaussian_blur(a, 4.0));
  EXPECT_LT(light, 1.0);
  EXPECT_LT(heavy, light);
  EXPECT_GT(heavy, 0.0);
  cv::Mat a16;
  a.convertTo(a16, CV_16U, 257.0);
  EXPECT_NEAR(ssim(a16, a16.clone()), 1.0, 1e-9);
  cv::Mat b16;
  gaussian_blur(a, 1.0).convertTo(b16, CV_16U, 257.0);
  EXPECT_NEAR(ssim(a16, b16), light, 1e-3) << "16-bit SSIM must match the 8-bit one";
}

TEST(SetQuality, MeansOverImagesAndPerImageTable) {
  SetQuality q;
  q.add({"a", "ra", {4.0, 30.0, false}, 0.8});
  q.add({"b", "rb", {0.0, kPsnrCapDb, true}, 1.0});
  const auto m = q.to_metrics();
  EXPECT_DOUBLE_EQ(*m.get("psnr_db"), 65.0);  // mean of per-image PSNR
  EXPECT_DOUBLE_EQ(*m.get("ssim"), 0.9);
  EXPECT_DOUBLE_EQ(*m.get("mse"), 2.0);
  EXPECT_DOUBLE_EQ(*m.get("psnr_db_min"), 30.0);
  EXPECT_DOUBLE_EQ(*m.get("capped_count"), 1.0);
  EXPECT_DOUBLE_EQ(*m.get("count"), 2.0);
  const auto* t = m.find_table("per_image");
  ASSERT_NE(t, nullptr);
  ASSERT_EQ(t->rows.size(), 2u);
  EXPECT_EQ(t->rows[1][0], "b");
  EXPECT_EQ(t->rows[1][4], true);

  const auto empty = SetQuality{}.to_metrics();
  EXPECT_DOUBLE_EQ(*empty.get("count"), 0.0);
  EXPECT_FALSE(empty.get("psnr_db").has_value());
}
