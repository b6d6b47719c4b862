// The photo protocol's plain functions: colour fit, interpolated /
// extrapolated views along the capture, seen counts.
#include "ibrflow/eval/capture_views.h"
#include "ibrflow/eval/color_fit.h"
#include "ibrflow/eval/frame_metrics.h"
#include "ibrflow/eval/seen_counts.h"

#include "ibrflow/image/quality.h"

#include "eval_source.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::eval;

namespace {

// The test scene's textured view at 0.4 of its levels (16..76 per channel),
// so gains up to 3 stay inside 8 bits.
cv::Mat pattern() {
  cv::Mat m;
  test::reference_image(0).convertTo(m, CV_8U, 0.4);
  return m;
}

cv::Mat all_set(const cv::Mat& like) { return cv::Mat(like.size(), CV_8U, cv::Scalar(255)); }

}  // namespace

TEST(ColorFit, RecoversAKnownGainAndOffsetOverCoveredPixels) {
  const cv::Mat render = pattern();
  // photo = gain * render + offset per channel (BGR), exactly representable.
  const double gain[3] = {2, 1, 3}, offset[3] = {10, 0, 4};
  cv::Mat photo(render.size(), CV_8UC3);
  for (int y = 0; y < render.rows; ++y)
    for (int x = 0; x < render.cols; ++x)
      for (int c = 0; c < 3; ++c)
        photo.at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uchar>(gain[c] * render.at<cv::Vec3b>(y, x)[c] + offset[c]);
  // Uncovered columns hold garbage the fit must ignore.
  cv::Mat shown = render.clone(), mask = all_set(render);
  shown.colRange(48, 64).setTo(cv::Scalar(255, 0, 255));
  mask.colRange(48, 64).setTo(0);
  const ColorFit f = fit_color(shown, photo, mask, 64);
  ASSERT_EQ(f.channels.size(), 3u);
  EXPECT_EQ(f.status, "fitted");
  EXPECT_EQ(f.pixels, 48u * 48u);
  EXPECT_FALSE(f.identity());
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(f.channels[static_cast<std::size_t>(c)].gain, gain[c], 1e-9) << c;
    EXPECT_NEAR(f.channels[static_cast<std::size_t>(c)].offset, offset[c], 1e-7) << c;
  }
  const cv::Mat fitted = apply_color_fit(shown, f);
  const auto raw = masked_psnr(shown, photo, mask), fit = masked_psnr(fitted, photo, mask);
  ASSERT_TRUE(raw && fit);
  EXPECT_LT(raw->db, 20.0);
  EXPECT_TRUE(fit->capped);
  EXPECT_EQ(fit->db, image::kPsnrCapDb);
}

TEST(ColorFit, AnExposureChangeWithNoiseScoresTheNoise) {
  const cv::Mat render = pattern();
  // photo = 1.5 render + 20 + n, n = +-2 in a checkerboard: the fit removes
  // the exposure, the noise stays (MSE ~ 4: ~42.1 dB).
  cv::Mat photo(render.size(), CV_8UC3);
  for (int y = 0; y < render.rows; ++y)
    for (int x = 0; x < render.cols; ++x)
      for (int c = 0; c < 3; ++c)
        photo.at<cv::Vec3b>(y, x)[c] =
            cv::saturate_cast<uchar>(1.5 * render.at<cv::Vec3b>(y, x)[c] + 20 + ((x + y) % 2 ? 2 : -2));
  const cv::Mat mask = all_set(render);
  const ColorFit f = fit_color(render, photo, mask, 64);
  for (const auto& c : f.channels) {
    EXPECT_NEAR(c.gain, 1.5, 0.05);
    EXPECT_NEAR(c.offset, 20, 1.5);
  }
  const double fitted = masked_psnr(apply_color_fit(render, f), photo, mask)->db;
  EXPECT_NEAR(fitted, 10 * std::log10(255.0 * 255.0 / 4.0), 1.0);
  EXPECT_LT(masked_psnr(render, photo, mask)->db, fitted - 10);
}

TEST(ColorFit, DegenerateFitsKeepTheIdentity) {
  const cv::Mat photo = pattern();
  // A constant render channel (green): gain undetermined, that channel only.
  cv::Mat render = pattern();
  std::vector<cv::Mat> ch;
  cv::split(render, ch);
  ch[1].setTo(77);
  cv::merge(ch, render);
  const ColorFit c = fit_color(render, photo, all_set(render), 64);
  EXPECT_TRUE(c.channels[0].fitted);
  EXPECT_FALSE(c.channels[1].fitted);
  EXPECT_EQ(c.channels[1].gain, 1.0);
  EXPECT_EQ(c.channels[1].offset, 0.0);
  EXPECT_NE(c.status.find("constant render channel g"), std::string::npos) << c.status;

  // Too few pixels, and none at all: identity everywhere, said so, all finite.
  cv::Mat few = cv::Mat::zeros(photo.size(), CV_8U);
  few(cv::Rect(0, 0, 3, 3)).setTo(255);
  for (const cv::Mat& m : {few, cv::Mat(cv::Mat::zeros(photo.size(), CV_8U))}) {
    const ColorFit f = fit_color(render, photo, m, 64);
    EXPECT_TRUE(f.identity());
    EXPECT_NE(f.status.find("too few pixels"), std::string::npos) << f.status;
    for (const auto& k : f.channels) EXPECT_TRUE(std::isfinite(k.gain) && std::isfinite(k.offset));
    EXPECT_EQ(cv::norm(apply_color_fit(render, f), render, cv::NORM_INF), 0.0);
  }
  // A flat image: every channel constant.
  const cv::Mat flat(photo.size(), CV_8UC3, cv::Scalar(9, 9, 9));
  EXPECT_TRUE(fit_color(flat, photo, all_set(flat), 1).identity());
  EXPECT_THROW(fit_color(render, photo(cv::Rect(0, 0, 10, 10)).clone(), all_set(render), 1), std::invalid_argument);
}

namespace {

std::vector<Eigen::Vector3d> line_of(int n, double step) {
  std::vector<Eigen::Vector3d> c;
  // A slight wobble across the line, as a hand-held capture.
  for (int i = 0; i < n; ++i) c.emplace_back(step * i, 0.02 * ((i % 2) ? 1 : -1), 0.01 * i);
  return c;
}

bool interpolated(const std::vector<Eigen::Vector3d>& train, const Eigen::Vector3d& c) {
  return place_view(capture_axis(train), train, c).interpolated;
}

}  // namespace

TEST(CaptureViews, EndsOfALineAreExtrapolatedItsMiddleInterpolated) {
  const auto train = line_of(5, 1.0);  // x = 0 .. 4
  const CaptureAxis a = capture_axis(train);
  ASSERT_TRUE(a.valid) << a.note;
  EXPECT_GT(std::abs(a.direction.x()), 0.99);
  EXPECT_FALSE(interpolated(train, {-1, 0, 0}));
  EXPECT_FALSE(interpolated(train, {5, 0, 0}));
  EXPECT_TRUE(interpolated(train, {2.5, 0.3, 0}));  // off the line, still between
  EXPECT_TRUE(interpolated(train, {0.5, 0, 0}));
  // On the last training centre: nothing beyond it.
  EXPECT_FALSE(interpolated(train, train.back()));
  const ViewPlacement mid = place_view(a, train, train[2]);
  EXPECT_NEAR(mid.position, 0.5, 0.01);
  EXPECT_EQ(mid.before + mid.after, 4);  // the camera at x = 2 is on neither side
}

TEST(CaptureViews, AnArcIsJudgedAlongItsChord) {
  std::vector<Eigen::Vector3d> train;
  auto on_arc = [](double deg) {
    const double r = deg * M_PI / 180;
    return Eigen::Vector3d(3 * std::sin(r), 0, 3 - 3 * std::cos(r));
  };
  for (int d = -60; d <= 60; d += 15) train.push_back(on_arc(d));
  EXPECT_FALSE(interpolated(train, on_arc(-70)));
  EXPECT_FALSE(interpolated(train, on_arc(75)));
  EXPECT_TRUE(interpolated(train, on_arc(8)));
  EXPECT_TRUE(interpolated(train, on_arc(-52)));
}

TEST(CaptureViews, DegenerateLayoutsHaveNoAxisAndExtrapolateEverything) {
  const std::vector<std::vector<Eigen::Vector3d>> layouts = {
      {}, {{1, 2, 3}}, {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}, {{1e6, 0, 0}, {1e6, 0, 0}}};
  const char* notes[] = {"no training cameras", "one training camera", "coincide", "coincide"};
  for (std::size_t i = 0; i < layouts.size(); ++i) {
    const CaptureAxis a = capture_axis(layouts[i]);
    EXPECT_FALSE(a.valid) << i;
    EXPECT_NE(a.note.find(notes[i]), std::string::npos) << a.note;
    const ViewPlacement p = place_view(a, layouts[i], {1, 2, 3.5});
    EXPECT_FALSE(p.interpolated) << i;
    EXPECT_TRUE(std::isfinite(p.position));
  }
  // Two distinct centres are enough for an axis.
  EXPECT_TRUE(interpolated({{0, 0, 0}, {2, 0, 0}}, {1, 0, 0}));
}

namespace {

// 64 x 48, f = 50, looking down +Z from (x, 0, 0).
data::Camera cam(const std::string& name, double x) {
  data::Camera c;
  c.name = name;
  c.width = 64, c.height = 48;
  c.fx = c.fy = 50;
  c.cx = 32, c.cy = 24;
  c.t = Eigen::Vector3d(-x, 0, 0);
  return c;
}

}  // namespace

TEST(SeenCounts, CountsTrainingViewsThatSeeAPlane) {
  const data::Camera view = cam("view", 0);
  cv::Mat depth(48, 64, CV_32F, cv::Scalar(4.0f));
  depth.row(0).setTo(0.0f);  // no surface: no geometry
  // A sees all of the plane; B (x = 1.02) sees X >= 1.02 - 2.56, i.e. pixel
  // columns u with (u + 0.5 - 32) * 4 / 50 >= -1.54: u >= 13; C looks away.
  data::Camera behind = cam("C", 0);
  behind.R = Eigen::Matrix3d(Eigen::Vector3d(-1, 1, -1).asDiagonal());  // pi about y: looks down -Z
  const std::vector<data::Camera> train = {cam("A", 0), cam("B", 1.02), behind};
  const cv::Mat counts = seen_counts(view, depth, train, {cv::Mat(), cv::Mat(), cv::Mat()}, 0.05);
  ASSERT_EQ(counts.type(), CV_32S);
  for (int x = 0; x < 64; ++x) {
    EXPECT_EQ(counts.at<int>(0, x), kNoGeometry) << x;
    EXPECT_EQ(counts.at<int>(10, x), x >= 13 ? 2 : 1) << x;
  }
  EXPECT_NEAR(geometry_share(counts), 47.0 / 48.0, 1e-12);
  EXPECT_NEAR(share_at_least(counts, 2), 47.0 * 51.0 / (48.0 * 64.0), 1e-12);
  EXPECT_EQ(cv::countNonZero(mask_at_least(counts, 2)), 47 * 51);

  // An occluder at depth 2 in front of A hides the plane from it; one at depth
  // 3.9 (within the 5 % tolerance of 4) does not.
  const cv::Mat near(48, 64, CV_32F, cv::Scalar(2.0f)), close(48, 64, CV_32F, cv::Scalar(3.9f));
  const cv::Mat occluded = seen_counts(view, depth, train, {near, cv::Mat(), cv::Mat()}, 0.05);
  EXPECT_EQ(occluded.at<int>(10, 5), 0);
  EXPECT_EQ(occluded.at<int>(10, 40), 1);
  EXPECT_EQ(seen_counts(view, depth, train, {close, cv::Mat(), cv::Mat()}, 0.05).at<int>(10, 5), 1);

  // The map's colours: grey no geometry, red one view, not black where seen.
  const cv::Mat img = seen_map_image(counts);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(img.at<cv::Vec3b>(10, 0), cv::Vec3b(0, 0, 220));
  EXPECT_NE(img.at<cv::Vec3b>(10, 40), img.at<cv::Vec3b>(10, 0));

  EXPECT_THROW(seen_counts(view, depth(cv::Rect(0, 0, 10, 10)).clone(), train, {{}, {}, {}}, 0.05),
               std::invalid_argument);
  EXPECT_THROW(seen_counts(view, depth, train, {{}}, 0.05), std::invalid_argument);
}

TEST(SeenCounts, SplattedPointsGiveTheNearestDepth) {
  const data::Camera c = cam("c", 0);
  // Two points on the optical axis (pixel 32, 24 area) and one behind the camera.
  const cv::Mat d = splat_depth(c, {{0, 0, 5}, {0, 0, 3}, {0, 0, -2}}, 2.0);
  EXPECT_FLOAT_EQ(d.at<float>(24, 32), 3.0f);
  EXPECT_FLOAT_EQ(d.at<float>(23, 31), 3.0f);
  EXPECT_EQ(d.at<float>(24, 36), 0.0f);  // beyond the disc
  EXPECT_EQ(d.at<float>(0, 0), 0.0f);
  EXPECT_EQ(cv::countNonZero(d), cv::countNonZero(d == 3.0f));
  // No points, a degenerate radius: an empty depth map, nothing thrown.
  EXPECT_EQ(cv::countNonZero(splat_depth(c, {}, 0.0)), 0);
}
