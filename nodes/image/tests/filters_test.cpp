#include "ibrflow/image/filters.h"

#include "ibrflow/image/pattern.h"

#include <gtest/gtest.h>

using namespace ibrflow::image;

namespace {

cv::Mat scene(int w = 64, int h = 48) {
  PatternSpec s;
  s.count = 1;
  s.width = w;
  s.height = h;
  return render_pattern(s)[0];
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

}  // namespace

TEST(Blur, SigmaZeroIsIdentity) {
  const cv::Mat m = scene();
  const cv::Mat b = gaussian_blur(m, 0.0);
  EXPECT_TRUE(same(m, b));
  EXPECT_NE(b.data, m.data) << "must be a copy, not a view of the input";
}

TEST(Blur, SmoothsButKeepsConstantsAndFormat) {
  const cv::Mat m = scene();
  const cv::Mat b = gaussian_blur(m, 2.0);
  EXPECT_EQ(b.type(), m.type());
  EXPECT_EQ(b.size(), m.size());
  cv::Mat dm, db;
  cv::Scalar mean, dev_m, dev_b;
  cv::meanStdDev(m, mean, dev_m);
  cv::meanStdDev(b, mean, dev_b);
  EXPECT_LT(dev_b[0], dev_m[0]);
  const cv::Mat flat(20, 20, CV_16UC1, cv::Scalar(1234));
  EXPECT_TRUE(same(gaussian_blur(flat, 3.0), flat));
  EXPECT_THROW(gaussian_blur(m, -1.0), std::invalid_argument);
}

TEST(Resize, SizesFromScaleOrWidth) {
  EXPECT_EQ(resized_size({640, 480}, ResizeMode::Scale, 0.5, 0), cv::Size(320, 240));
  EXPECT_EQ(resized_size({641, 481}, ResizeMode::Scale, 0.5, 0), cv::Size(321, 241));
  EXPECT_EQ(resized_size({640, 480}, ResizeMode::Width, 0, 100), cv::Size(100, 75));
  EXPECT_EQ(resized_size({640, 480}, ResizeMode::Scale, 0.0001, 0), cv::Size(1, 1));
  EXPECT_EQ(resized_size({3, 1000}, ResizeMode::Width, 0, 1), cv::Size(1, 333));
  EXPECT_THROW(resized_size({0, 10}, ResizeMode::Scale, 1.0, 0), std::invalid_argument);
  EXPECT_THROW(resized_size({10, 10}, ResizeMode::Width, 1.0, 0), std::invalid_argument);
  EXPECT_EQ(resize_mode_from_string("width"), ResizeMode::Width);
  EXPECT_FALSE(resize_mode_from_string("height").has_value());
}

TEST(Resize, AreaAveragesWhenShrinkingAndSameSizeCopies) {
  cv::Mat m(2, 4, CV_8UC1);
  const std::uint8_t px[] = {0, 100, 10, 10, 200, 100, 30, 50};
  std::copy(std::begin(px), std::end(px), m.data);
  const cv::Mat half = resize_image(m, {2, 1});
  EXPECT_EQ(half.at<std::uint8_t>(0, 0), 100);  // (0 + 100 + 200 + 100) / 4
  EXPECT_EQ(half.at<std::uint8_t>(0, 1), 25);   // (10 + 10 + 30 + 50) / 4
  const cv::Mat s = scene();
  EXPECT_TRUE(same(resize_image(s, s.size()), s));
  const cv::Mat up = resize_image(s, {128, 96});
  EXPECT_EQ(up.size(), cv::Size(128, 96));
  EXPECT_EQ(up.type(), s.type());
}
