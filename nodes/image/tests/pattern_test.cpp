#include "ibrflow/image/pattern.h"

#include "ibrflow/data/image_set.h"
#include "ibrflow/hash.h"
#include "ibrflow/node.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <set>

using namespace ibrflow;
using namespace ibrflow::image;

namespace {

std::string pixel_hash(const cv::Mat& m) {
  Sha256 h;
  for (int y = 0; y < m.rows; ++y) h.update(m.ptr(y), m.cols * m.elemSize());
  return h.hex();
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_L1) / static_cast<double>(a.total() * a.channels());
}

PatternSpec small(std::uint32_t seed = 1) {
  PatternSpec s;
  s.count = 3;
  s.width = 96;
  s.height = 64;
  s.seed = seed;
  return s;
}

}  // namespace

TEST(Pattern, DistributionsAreFixedFunctionsOfTheEngine) {
  std::mt19937 g;  // default seed 5489; the standard fixes its first output: 3499211612
  EXPECT_DOUBLE_EQ(uniform01(g), 3499211612.0 / 4294967296.0);
  std::mt19937 h;
  std::set<int> seen;
  for (int i = 0; i < 2000; ++i) {
    const int v = uniform_int(h, -2, 3);
    ASSERT_GE(v, -2);
    ASSERT_LE(v, 3);
    seen.insert(v);
    const double u = uniform(h, 0.25, 0.5);
    ASSERT_GE(u, 0.25);
    ASSERT_LT(u, 0.5);
  }
  EXPECT_EQ(seen.size(), 6u);
  EXPECT_EQ(uniform_int(h, 7, 7), 7);
}

TEST(Pattern, SameSeedGivesIdenticalImagesAndPngBytes) {
  const auto a = render_pattern(small());
  const auto b = render_pattern(small());
  ASSERT_EQ(a.size(), 3u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].type(), CV_8UC3);
    EXPECT_EQ(a[i].size(), cv::Size(96, 64));
    EXPECT_EQ(pixel_hash(a[i]), pixel_hash(b[i])) << "view " << i;
  }
  test::TempDir tmp;
  std::string png[2];
  for (int k = 0; k < 2; ++k) {
    ArtifactWriter w(tmp / std::to_string(k), DataType::ImageSet);
    data::write_image_set(w, k == 0 ? a : b);
    png[k] = sha256_file(w.finish().file("0002.png"));
  }
  EXPECT_EQ(png[0], png[1]);
}

// Pins the output: if this changes, the images changed, so bump the version
// of ibr.image.pattern (it is part of every downstream cache key). It also
// fails if a compiler contracts a*b+c into FMA (-ffp-contract=fast, the GNU
// dialect default on FMA targets); -std=c++20 keeps it off.
TEST(Pattern, OutputIsPinned) {
  PatternSpec s = small(7);
  s.count = 2;
  EXPECT_EQ(pixel_hash(render_pattern(s)[1]), "c28d150c752f3f7f573eac7a463aa6b6430632b54c943e689ac453eb20f65a96");
}

TEST(Pattern, SeedChangesTheScene) {
  const auto a = render_pattern(small(1));
  const auto b = render_pattern(small(2));
  EXPECT_GT(mean_abs_diff(a[0], b[0]), 5.0);
}

TEST(Pattern, MoreViewsKeepTheEarlierOnes) {
  PatternSpec longer = small(3);
  longer.count = 5;
  EXPECT_EQ(pixel_hash(render_pattern(small(3))[1]), pixel_hash(render_pattern(longer)[1]));
}

TEST(Pattern, ConsecutiveViewsOverlapWithTheCameraShift) {
  PatternSpec s = small(4);
  s.width = 160;
  s.height = 120;
  s.overlap = 0.75;
  const StreetScene scene(s);
  const cv::Mat a = scene.render(0), b = scene.render(1);
  // Facades sit at depth 1 with focal length = height, so they move by
  // (1 - overlap) * width px between views.
  const int shift = static_cast<int>((1.0 - s.overlap) * s.width);
  EXPECT_DOUBLE_EQ(scene.camera_x(1) - scene.camera_x(0), shift / 120.0);
  const cv::Rect band(0, 30, s.width - shift, 50);  // facade rows, above the ground
  const cv::Mat left = a(band + cv::Point(shift, 0)), right = b(band);
  const double aligned = mean_abs_diff(left, right);
  const double unaligned = mean_abs_diff(a(band), b(band));
  EXPECT_LT(aligned, 0.5 * unaligned) << "aligned " << aligned << " unaligned " << unaligned;
}

TEST(Pattern, LooksLikeAScene) {
  const cv::Mat m = render_pattern(small(5))[0];
  cv::Scalar mean, dev;
  cv::meanStdDev(m, mean, dev);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(mean[c], 40.0);
    EXPECT_LT(mean[c], 220.0);
    EXPECT_GT(dev[c], 15.0) << "channel " << c << " has too little texture";
  }
  // The top row is sky or building, the bottom row is street: they differ.
  EXPECT_GT(mean_abs_diff(m.row(0), m.row(m.rows - 1)), 10.0);
}

TEST(Pattern, RefusesHugeOrInvalidSpecs) {
  PatternSpec s;
  s.count = 256;
  s.width = 8192;
  s.height = 8192;
  auto msg = test::error_of<NodeError>([&] { StreetScene scene(s); });
  EXPECT_NE(msg.find("MPixel"), std::string::npos) << msg;
  EXPECT_NE(msg.find("256 images of 8192x8192"), std::string::npos) << msg;
  s = PatternSpec{};
  s.width = 4;
  msg = test::error_of<NodeError>([&] { check_pattern_spec(s); });
  EXPECT_NE(msg.find("'width'"), std::string::npos) << msg;
  s = PatternSpec{};
  s.count = 0;
  msg = test::error_of<NodeError>([&] { check_pattern_spec(s); });
  EXPECT_NE(msg.find("'count'"), std::string::npos) << msg;
  s.count = 2;
  EXPECT_NO_THROW(check_pattern_spec(s));
  msg = test::error_of<NodeError>([&] { StreetScene(s).render(2); });
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
}
