// The detector's pyramid, filter responses and box mapping with a filter
// made from a known pattern: wherever and at whatever scale the pattern is
// pasted, the box comes back.
#include "ibrflow/cad_database/hog.h"
#include "ibrflow/detect_cars/detector.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace ibrflow;
using namespace ibrflow::detect_cars;

namespace {

// A 96 x 48 px pattern: a dark body with bright windows, like a car's side.
cv::Mat pattern() {
  cv::Mat p(48, 96, CV_8UC3, cv::Scalar(40, 40, 160));
  cv::rectangle(p, {20, 6, 24, 14}, cv::Scalar(230, 230, 230), cv::FILLED);
  cv::rectangle(p, {52, 6, 24, 14}, cv::Scalar(230, 230, 230), cv::FILLED);
  cv::circle(p, {20, 42}, 8, cv::Scalar(10, 10, 10), cv::FILLED);
  cv::circle(p, {76, 42}, 8, cv::Scalar(10, 10, 10), cv::FILLED);
  return p;
}

cv::Mat background(cv::Size s) {
  cv::Mat b(s, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(b, cv::RNG::UNIFORM, 90, 140);
  cv::GaussianBlur(b, b, {0, 0}, 3);
  return b;
}

// A filter that is the pattern's own HOG window (12 x 6 cells, 1 cell of
// context) less its mean: HOG cells are never negative, so an uncentred
// filter would score any texture. The bias keeps other windows negative.
DetectorModel pattern_model() {
  Component c;
  c.name = "pattern";
  c.rows = 6, c.cols = 12, c.pad = 1;
  cv::Mat patch = background({(c.filter_cols() + 2) * 8, (c.filter_rows() + 2) * 8});
  pattern().copyTo(patch(cv::Rect(16, 16, 96, 48)));
  const auto m = cad_database::hog(patch, 8);
  c.w = cad_database::hog_window(m, 1, 1, c.filter_rows(), c.filter_cols());
  double mean = 0;
  for (float v : c.w) mean += v / c.w.size();
  for (float& v : c.w) v -= static_cast<float>(mean);
  double n2 = 0;
  for (float v : c.w) n2 += double(v) * v;
  c.bias = -0.5 * n2;
  c.calibration = {-20.0 / n2, 0.0};
  DetectorModel d;
  d.components.push_back(c);
  return d;
}

}  // namespace

TEST(Detector, FilterResponsePeaksWhereTheFilterCameFrom) {
  const DetectorModel d = pattern_model();
  cv::Mat img = background({320, 240});
  pattern().copyTo(img(cv::Rect(104, 80, 96, 48)));  // cells (13, 10)
  const auto map = cad_database::hog(img, 8);
  const cv::Mat r = filter_response(map, d.components[0], 0);
  cv::Point at;
  cv::minMaxLoc(r, nullptr, nullptr, nullptr, &at);
  EXPECT_EQ(at, cv::Point(12, 9));  // the window starts one context cell earlier
}

TEST(Detector, FindsThePatternAtItsPlaceAndScale) {
  const DetectorModel d = pattern_model();
  DetectOptions o;
  o.threshold = 0.5;
  o.min_height_px = 40;
  for (const double scale : {1.0, 1.5, 2.3}) {
    cv::Mat img = background({640, 400});
    cv::Mat p;
    cv::resize(pattern(), p, {}, scale, scale, cv::INTER_LINEAR);
    const cv::Rect where(200, 150, p.cols, p.rows);
    p.copyTo(img(where));
    const auto found = detect(img, d, o);
    ASSERT_FALSE(found.empty()) << "scale " << scale;
    const data::Box truth{double(where.x), double(where.y), double(where.x + where.width),
                          double(where.y + where.height)};
    EXPECT_GT(data::iou(found[0].box, truth), 0.7)
        << "scale " << scale << ": " << found[0].box.x0 << "," << found[0].box.y0 << " " << found[0].box.width();
    EXPECT_FALSE(found[0].truncated);
    EXPECT_GT(found[0].score, 0.5);
    EXPECT_LE(found.size(), 2u) << "scale " << scale;
  }
}

TEST(Detector, CutByTheBorderIsFoundAndFlaggedTruncated) {
  const DetectorModel d = pattern_model();
  cv::Mat img = background({400, 300});
  // A quarter of the pattern past the left border.
  pattern()(cv::Rect(24, 0, 72, 48)).copyTo(img(cv::Rect(0, 120, 72, 48)));
  DetectOptions o;
  o.threshold = 0.2;
  const auto found = detect(img, d, o);
  ASSERT_FALSE(found.empty());
  EXPECT_TRUE(found[0].truncated);
  EXPECT_EQ(found[0].box.x0, 0.0);
}

TEST(Detector, TinyEmptyAndHugeImagesGiveBoxesOrNoneNeverACrash) {
  const DetectorModel d = pattern_model();
  DetectOptions o;
  EXPECT_TRUE(detect(cv::Mat(3, 3, CV_8UC3, cv::Scalar(0)), d, o).empty());
  EXPECT_TRUE(detect(background({64, 48}), DetectorModel{}, o).empty());
  EXPECT_THROW(detect(cv::Mat(), d, o), std::invalid_argument);
  EXPECT_THROW(detect(cv::Mat(40, 40, CV_8U), d, o), std::invalid_argument);
  // The pattern filling the whole image (no context, its outline is the
  // image border): searched down to a tenth of the size, boxes inside it.
  cv::Mat big;
  cv::resize(pattern(), big, {960, 480});
  o.threshold = 0.0;
  const auto found = detect(big, d, o);
  double best = 0;
  for (const auto& f : found) {
    best = std::max(best, data::iou(f.box, {0, 0, 960, 480}));
    EXPECT_TRUE(f.box.x0 >= 0 && f.box.x1 <= 960 && f.box.y0 >= 0 && f.box.y1 <= 480);
  }
  EXPECT_GT(best, 0.5);
}
