// Labels and renders: round trips, the Table 3.1 proportions, label-image
// colours, and the errors a bad value or a broken file gives.
#include "ibrflow/data/labels.h"
#include "ibrflow/data/image_set.h"
#include "ibrflow/data/renders.h"

#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {

auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }

// 4 superpixels in a 4x2 id map: columns are ids.
cv::Mat ids() {
  cv::Mat m(2, 4, CV_32S);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) m.at<int>(y, x) = x;
  return m;
}

LabelView view(const std::string& name, std::vector<int> labels) {
  LabelView v;
  v.name = name;
  for (int l : labels) {
    SuperpixelLabel s;
    s.label = l;
    s.probability = l < 0 ? 0 : 0.75;
    s.log_likelihood = {-1.5, -std::numeric_limits<double>::infinity(), -3.25};
    s.views = 2;
    s.real_samples = 5;
    v.labels.push_back(s);
  }
  return v;
}

Artifact write(const TempDir& t, const std::vector<LabelView>& views) {
  ArtifactWriter w(t / "labels", DataType::Labels);
  write_labels(w, views, std::vector<cv::Mat>(views.size(), ids()));
  return w.finish();
}

}  // namespace

TEST(Labels, RoundTripKeepsEveryFieldAndStoresMinusInfinityAsLogZero) {
  TempDir t;
  const Artifact a = write(t, {view("a", {0, 1, 2, -1}), view("b", {2, 2, 0, 1})});
  const auto back = read_labels(a);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].name, "b");
  ASSERT_EQ(back[0].labels.size(), 4u);
  EXPECT_EQ(back[0].labels[2].label, 2);
  EXPECT_EQ(back[0].labels[3].label, kLabelNone);
  EXPECT_DOUBLE_EQ(back[0].labels[0].probability, 0.75);
  EXPECT_DOUBLE_EQ(back[0].labels[0].log_likelihood[0], -1.5);
  EXPECT_EQ(back[0].labels[0].log_likelihood[1], kLogZero);
  EXPECT_EQ(back[0].labels[1].real_samples, 5);
}

TEST(Labels, ProportionsArePercentPerViewWithMeanAndStd) {
  TempDir t;
  const Artifact a = write(t, {view("a", {0, 0, 1, 2}), view("b", {0, 1, 1, 1})});
  const json& p = a.meta().at("label_proportions");
  EXPECT_DOUBLE_EQ(p["FPLAN"]["mean"].get<double>(), 37.5);  // 50 and 25
  EXPECT_DOUBLE_EQ(p["FPLAN"]["std"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(p["PLAN"]["mean"].get<double>(), 50.0);  // 25 and 75
  EXPECT_DOUBLE_EQ(p["SWARP"]["mean"].get<double>(), 12.5);
  std::ifstream csv(a.file("proportions.csv"));
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header, "view,FPLAN,PLAN,SWARP,none");
  EXPECT_EQ(row, "a,50.00,25.00,25.00,0.00");
}

TEST(Labels, LabelImageUsesTheFigure39Colours) {
  const cv::Mat img = label_image(ids(), view("a", {0, 1, 2, -1}));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), label_colour(0));
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), label_colour(2));
  EXPECT_EQ(img.at<cv::Vec3b>(1, 3), cv::Vec3b(0, 0, 0));
  EXPECT_GT(label_colour(2)[0], label_colour(2)[2]);  // SWARP is blue (BGR)
  EXPECT_GT(label_colour(0)[2], label_colour(0)[0]);  // FPLAN is red
  EXPECT_NE(label_colour(0), label_colour(1));
  EXPECT_NE(error_of([] { label_image(ids(), view("short", {0, 1})); }).find("id 2"), std::string::npos);
}

TEST(Labels, BadValuesAreRefusedNamingTheSuperpixel) {
  TempDir t;
  auto v = view("a", {0, 1, 2, 0});
  v.labels[3].probability = std::nan("");
  EXPECT_NE(error_of([&] { write(t, {v}); }).find("superpixel 3"), std::string::npos);
  v = view("a", {0, 1, 7, 0});
  EXPECT_NE(error_of([&] { write(t, {v}); }).find("label 7"), std::string::npos);
  ArtifactWriter w(t / "x", DataType::Labels);
  EXPECT_NE(error_of([&] { write_labels(w, {view("a", {0})}, {}); }).find("segmentations"), std::string::npos);
}

TEST(Labels, TruncatedFileIsNamed) {
  TempDir t;
  const Artifact a = write(t, {view("a", {0, 1, 2, 0})});
  std::ofstream(a.file("0000.labels.npy"), std::ios::trunc) << "xx";
  EXPECT_NE(error_of([&] { read_labels(a); }).find("0000.labels.npy"), std::string::npos);
}

TEST(Renders, RoundTripWithCoverageAndTiming) {
  TempDir t;
  ArtifactWriter w(t / "r", DataType::Renders);
  RenderedFrame f;
  f.name = "held0";
  f.camera.name = "held0";
  f.camera.width = 8;
  f.camera.height = 6;
  f.camera.fx = f.camera.fy = 10;
  f.image = cv::Mat(6, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  f.coverage = cv::Mat(6, 8, CV_8U, cv::Scalar(0));
  f.coverage(cv::Rect(0, 0, 4, 6)).setTo(255);
  f.frame_ms = 2.5;
  f.depth = cv::Mat(6, 8, CV_32F, cv::Scalar(0));
  f.depth.at<float>(1, 2) = 3.25f;
  f.source_views = {"a", "b"};
  RenderTiming tm;
  tm.frames = 30;
  tm.warmup = 3;
  tm.frame_ms_median = 2.5;
  tm.frame_ms_p95 = 3.0;
  write_renders(w, "Selective", "prefactored", {f, f}, tm, {{"renderer", "llvmpipe"}});
  const Artifact a = w.finish();
  const RendersInfo r = read_renders(a);
  EXPECT_EQ(r.method, "Selective");
  EXPECT_EQ(r.solver, "prefactored");
  EXPECT_EQ(r.timing.frames, 30);
  EXPECT_DOUBLE_EQ(r.timing.frame_ms_p95, 3.0);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].image.at<cv::Vec3b>(2, 2), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(cv::countNonZero(r.frames[1].coverage), 24);
  EXPECT_EQ(r.frames[0].source_views.size(), 2u);
  ASSERT_EQ(r.frames[1].depth.type(), CV_32F);
  EXPECT_FLOAT_EQ(r.frames[1].depth.at<float>(1, 2), 3.25f);
  EXPECT_EQ(r.extra.at("renderer"), "llvmpipe");
  EXPECT_TRUE(a.has_file("images.json"));
}

TEST(Renders, MismatchedSizesAndNonFiniteTimesAreRefused) {
  TempDir t;
  ArtifactWriter w(t / "r", DataType::Renders);
  RenderedFrame a, b;
  a.name = "a";
  a.image = cv::Mat(4, 4, CV_8UC3, cv::Scalar(0));
  b = a;
  b.name = "b";
  b.image = cv::Mat(5, 4, CV_8UC3, cv::Scalar(0));
  EXPECT_NE(error_of([&] { write_renders(w, "FPLAN", "", {a, b}, {}); }).find("frame 1 ('b')"), std::string::npos);
  a.frame_ms = std::numeric_limits<double>::infinity();
  EXPECT_NE(error_of([&] { write_renders(w, "FPLAN", "", {a}, {}); }).find("not finite"), std::string::npos);
}
