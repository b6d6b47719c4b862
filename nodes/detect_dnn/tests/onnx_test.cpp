// The ONNX path end to end on the hand-written YOLOv8-style network of
// tiny_onnx.h: readNetFromONNX, the YOLOv8 and YOLOv5 layouts found by
// shape, pixel coordinates, letterbox.
#include "expect_box.h"
#include "tiny_darknet.h"
#include "tiny_onnx.h"

#include "ibrflow/detect_dnn/dnn.h"

#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::detect_dnn;

namespace {

class TinyOnnx : public ::testing::Test {
 protected:
  void SetUp() override {
    f_.weights = tmp_ / "tiny.onnx";
    test::write_tiny_onnx(f_.weights);
    o_.input_width = o_.input_height = 32;
    o_.keep_classes = "";
  }
  test::TempDir tmp_;
  NetworkFiles f_;
  DnnOptions o_;
};

}  // namespace

TEST_F(TinyOnnx, FindsThePatchWithTheYolov8Layout) {
  Network n(f_, o_);
  EXPECT_EQ(n.format(), "onnx");
  EXPECT_NE(n.layout().find("[4+C, N] C=2"), std::string::npos) << n.layout();
  EXPECT_EQ(n.class_names(), (std::vector<std::string>{"class_0", "class_1"}));
  const auto found = n.detect(test::patch_image({32, 32}, {{{10, 18, 4, 4}, test::red()}}));
  ASSERT_EQ(found.size(), 1u);
  test::expect_box(found[0], {6, 18, 18, 22}, "class_0", 0.01);
  EXPECT_NEAR(found[0].score, test::sigmoid(10), 1e-4);
}

TEST_F(TinyOnnx, LetterboxedWithClassNames) {
  std::ofstream(tmp_ / "names") << "car\nperson\n";
  f_.classes = tmp_ / "names";
  o_.letterbox = true;
  o_.keep_classes = "person";
  Network n(f_, o_);
  // 64x32 at half size with 8 px of grey above: cell (1, 1) of the input.
  const auto found =
      n.detect(test::patch_image({64, 32}, {{{20, 4, 8, 8}, test::blue()}, {{2, 2, 4, 4}, test::red()}}));
  ASSERT_EQ(found.size(), 1u);
  test::expect_box(found[0], {12, 4, 36, 12}, "person", 0.01);
  EXPECT_TRUE(n.detect(cv::Mat(32, 64, CV_8UC3, cv::Scalar::all(0))).empty());
}

TEST_F(TinyOnnx, Yolov5RowsWithObjectness) {
  test::write_tiny_onnx(f_.weights, true);
  Network n(f_, o_);
  EXPECT_NE(n.layout().find("[N, 5+C] C=2"), std::string::npos) << n.layout();
  // A dim car: objectness and class both sigmoid(20 r - 10), as in tiny_darknet.h.
  const auto found = n.detect(test::patch_image({32, 32}, {{{10, 18, 4, 4}, test::red(170)}}));
  ASSERT_EQ(found.size(), 1u);
  test::expect_box(found[0], {6, 18, 18, 22}, "class_0", 0.01);
  EXPECT_NEAR(found[0].score, test::tiny_score(170), 1e-3);
}
