// Output decoding on tensors built in code: the ONNX layouts (YOLOv5/v7
// [1, N, 5+C], YOLOv8 [1, 4+C, N]) in the corners a tiny network does not
// reach (ambiguous shapes, normalised coordinates, bad shapes), Darknet rows,
// the input mapping. Whole networks run in network_test.cpp (Darknet) and
// onnx_test.cpp.
#include "ibrflow/detect_dnn/dnn.h"

#include "ibrflow_test/error_of.h"

#include <gtest/gtest.h>

#include <limits>

using namespace ibrflow;
using namespace ibrflow::detect_dnn;

namespace {

using Row = std::vector<float>;

// [1, N, K] from candidate rows, or [1, K, N] attributes first (YOLOv8).
cv::Mat to_tensor(const std::vector<Row>& rows, bool attributes_first) {
  const int n = static_cast<int>(rows.size()), k = static_cast<int>(rows.front().size());
  cv::Mat t(attributes_first ? std::vector<int>{1, k, n} : std::vector<int>{1, n, k}, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < k; ++a)
      (attributes_first ? t.ptr<float>(0, a)[i] : t.ptr<float>(0, i)[a]) =
          rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(a)];
  return t;
}
cv::Mat rows_tensor(const std::vector<Row>& rows) { return to_tensor(rows, false); }
cv::Mat columns_tensor(const std::vector<Row>& rows) { return to_tensor(rows, true); }

// `n` candidates that score nothing, so tensors have real-export proportions.
std::vector<Row> background(int n, int k, float cx = 300) {
  return std::vector<Row>(static_cast<std::size_t>(n), [&] {
    Row r(static_cast<std::size_t>(k), 0.0f);
    r[0] = cx;
    r[1] = 200;
    r[2] = r[3] = 10;
    return r;
  }());
}

void expect_layout(const OutputLayout& l, bool attributes_first, bool objectness, int classes) {
  EXPECT_EQ(l.attributes_first, attributes_first);
  EXPECT_EQ(l.objectness, objectness);
  EXPECT_EQ(l.classes, classes);
}

// Exactly one candidate, of class `cls` and `score`, in `box`.
void expect_single(const std::vector<Candidate>& c, int cls, double score, data::Box box) {
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].cls, cls);
  EXPECT_NEAR(c[0].score, score, 1e-6);
  EXPECT_NEAR(c[0].box.x0, box.x0, 1e-4);
  EXPECT_NEAR(c[0].box.y0, box.y0, 1e-4);
  EXPECT_NEAR(c[0].box.x1, box.x1, 1e-4);
  EXPECT_NEAR(c[0].box.y1, box.y1, 1e-4);
}

}  // namespace

TEST(OnnxLayout, RowsWithObjectnessLikeYolov5) {
  auto rows = background(20, 5 + 3);
  rows[4] = {100, 50, 40, 20, 0.9f, 0.1f, 0.8f, 0.3f};  // class 1, score 0.72
  rows[7] = {10, 10, 4, 4, 0.3f, 0.9f, 0.0f, 0.0f};     // 0.27: below
  const cv::Mat t = rows_tensor(rows);
  const OutputLayout l = onnx_layout(t);
  expect_layout(l, false, true, 3);
  expect_single(decode_output(t, l, {640, 640}, 0.5), 1, 0.72, {80, 40, 120, 60});
}

TEST(OnnxLayout, AttributesFirstWithoutObjectnessLikeYolov8) {
  auto rows = background(30, 4 + 2);
  rows[3] = {100, 50, 40, 20, 0.2f, 0.7f};
  const cv::Mat t = columns_tensor(rows);  // [1, 6, 30]
  const OutputLayout l = onnx_layout(t);
  expect_layout(l, true, false, 2);
  expect_single(decode_output(t, l, {640, 640}, 0.5), 1, 0.7, {80, 40, 120, 60});
}

TEST(OnnxLayout, KnownClassesDecideObjectnessAndAxis) {
  // [1, N, 4 + C]: rows without objectness only a names file can tell apart.
  auto rows = background(20, 4 + 3);
  rows[0] = {100, 50, 40, 20, 0.1f, 0.1f, 0.9f};
  const cv::Mat t = rows_tensor(rows);
  EXPECT_TRUE(onnx_layout(t).objectness);  // guessed: 2 classes after objectness
  const OutputLayout l = onnx_layout(t, 3);
  expect_layout(l, false, false, 3);
  expect_single(decode_output(t, l, {640, 640}, 0.5), 2, 0.9, {80, 40, 120, 60});
  // Fewer candidates than attributes: the axis is the one that fits the classes.
  auto few_rows = background(5, 5 + 3);
  few_rows[1] = {100, 50, 40, 20, 0.9f, 0.9f, 0, 0};
  const cv::Mat few = rows_tensor(few_rows);       // [1, 5, 8]
  EXPECT_TRUE(onnx_layout(few).attributes_first);  // shape alone misleads
  EXPECT_FALSE(onnx_layout(few, 3).attributes_first);
  EXPECT_EQ(decode_output(few, onnx_layout(few, 3), {640, 640}, 0.5).size(), 1u);
}

TEST(OnnxLayout, NormalisedCoordinatesAreScaledToTheInput) {
  auto rows = background(20, 5 + 1, 0.5f);
  for (auto& r : rows) r[1] = 0.5f, r[2] = r[3] = 0.1f;
  rows[2] = {0.25f, 0.5f, 0.1f, 0.2f, 0.9f, 0.9f};
  const cv::Mat t = rows_tensor(rows);
  expect_single(decode_output(t, onnx_layout(t), {640, 320}, 0.5), 0, 0.81, {128, 128, 192, 192});
}

TEST(OnnxLayout, ShapesOfNoKnownLayoutAreNamed) {
  auto error = [](auto&& f) { return test::error_of<std::invalid_argument>(f); };
  const cv::Mat t4(std::vector<int>{1, 3, 20, 85}, CV_32F, cv::Scalar(0));
  EXPECT_NE(error([&] { onnx_layout(t4); }).find("[1, 3, 20, 85]"), std::string::npos);
  const cv::Mat thin(std::vector<int>{1, 3, 4}, CV_32F, cv::Scalar(0));
  EXPECT_NE(error([&] { onnx_layout(thin); }).find("neither [1, N, 5 + C]"), std::string::npos);
  const cv::Mat rows = rows_tensor(background(20, 7));
  EXPECT_NE(error([&] { onnx_layout(rows, 80); }).find("for 80 classes"), std::string::npos);
  OutputLayout l = onnx_layout(rows);
  l.classes = 5;
  EXPECT_NE(error([&] { decode_output(rows, l, {64, 64}, 0.5); }).find("attributes"), std::string::npos);
}

TEST(DarknetLayout, ScoresAreAlreadyTimesObjectness) {
  const cv::Mat t = (cv::Mat_<float>(2, 7) << 0.5f, 0.25f, 0.5f, 0.25f, 0.9f, 0.0f, 0.6f,  //
                     0.1f, 0.1f, 0.1f, 0.1f, 0.9f, 0.4f, 0.0f);
  const OutputLayout l = darknet_layout(t);
  EXPECT_EQ(l.classes, 2);
  expect_single(decode_output(t, l, {64, 32}, 0.5), 1, 0.6, {16, 4, 48, 12});  // 0.6, not 0.9 x 0.6
  EXPECT_THROW(darknet_layout(cv::Mat(3, 5, CV_32F, cv::Scalar(0))), std::invalid_argument);
}

TEST(DarknetLayout, NonFiniteOutputsAreSkipped) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat t = (cv::Mat_<float>(2, 6) << nan, 0.5f, 0.1f, 0.1f, 0.9f, 0.9f,  //
                     0.5f, 0.5f, 0.1f, 0.1f, 0.9f, nan);
  EXPECT_TRUE(decode_output(t, darknet_layout(t), {32, 32}, 0.1).empty());
}

TEST(Mapping, LetterboxAndStretchMapBack) {
  InputMapping m{0.5, 0.5, 0, 8};
  const data::Box b = m.to_image({4, 12, 16, 16});
  EXPECT_DOUBLE_EQ(b.x0, 8);
  EXPECT_DOUBLE_EQ(b.y0, 8);
  EXPECT_DOUBLE_EQ(b.x1, 32);
  EXPECT_DOUBLE_EQ(b.y1, 16);
  DnnOptions o;
  InputMapping s;
  const cv::Mat blob = make_blob(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(255)), o, {32, 32}, &s);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], 32);
  EXPECT_NEAR(blob.ptr<float>(0, 0)[0], 1.0f, 1e-6);  // scale 1/255
  EXPECT_DOUBLE_EQ(s.scale_x, 0.5);
  EXPECT_DOUBLE_EQ(s.scale_y, 32.0 / 48.0);
  EXPECT_THROW(make_blob(cv::Mat(), o, {32, 32}, &s), std::invalid_argument);
}
