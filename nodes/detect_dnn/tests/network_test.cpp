// The hand-written Darknet network of tiny_darknet.h through OpenCV DNN:
// loading, stretch and letterbox, decoding, the class filter, thresholds,
// NMS, and the errors of bad files.
#include "expect_box.h"
#include "tiny_darknet.h"

#include "ibrflow/detect_dnn/dnn.h"

#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::detect_dnn;
using test::blue;
using test::expect_box;
using test::patch_image;
using test::red;

namespace {

class TinyNetwork : public ::testing::Test {
 protected:
  void SetUp() override {
    net_ = test::write_tiny_darknet(tmp_ / "net");
    o_.input_width = o_.input_height = 32;
    o_.keep_classes = "";
  }
  NetworkFiles files(bool classes = true) const {
    NetworkFiles f;
    f.weights = net_.weights;
    f.config = net_.cfg;
    if (classes) f.classes = net_.classes;
    return f;
  }
  std::vector<data::Detection> detect(const cv::Mat& img) { return Network(files(), o_).detect(img); }
  std::string load_error(const NetworkFiles& f) {
    return test::error_of<std::invalid_argument>([&] { Network n(f, o_); });
  }

  test::TempDir tmp_;
  test::TinyNet net_;
  DnnOptions o_;
};

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_F(TinyNetwork, FindsEachPatchInItsCellWithItsClass) {
  // Red in cell (1, 2), blue in cell (3, 0); the input is the image.
  const cv::Mat img = patch_image({32, 32}, {{{10, 18, 4, 4}, red()}, {{26, 2, 4, 4}, blue()}});
  Network n(files(), o_);
  EXPECT_EQ(n.format(), "darknet");
  EXPECT_EQ(n.class_names(), (std::vector<std::string>{"car", "person"}));
  const auto found = n.detect(img);
  ASSERT_EQ(found.size(), 2u);
  const auto& car = found[0].cls == "car" ? found[0] : found[1];
  const auto& person = found[0].cls == "car" ? found[1] : found[0];
  expect_box(car, {4, 20, 16, 24}, "car");
  expect_box(person, {20, 4, 32, 8}, "person");
  EXPECT_NEAR(car.score, test::tiny_score(255), 1e-3);
  EXPECT_FALSE(car.truncated);
  EXPECT_TRUE(person.truncated);  // reaches the right border
}

TEST_F(TinyNetwork, StretchScalesEachAxisBack) {
  // 64x48 stretched to 32x32: x / 2, y / 1.5. The patch lands in cell (1, 2).
  const auto found = detect(patch_image({64, 48}, {{{20, 27, 8, 6}, red()}}));
  ASSERT_EQ(found.size(), 1u);
  expect_box(found[0], {8, 30, 32, 36}, "car");
}

TEST_F(TinyNetwork, LetterboxUndoesScaleAndPadding) {
  // 64x32 at half size, 8 px of grey above and below: the patch is in cell
  // (1, 1) of the input, whose box maps back to [8, 32) x [8, 16).
  o_.letterbox = true;
  const cv::Mat img = patch_image({64, 32}, {{{20, 4, 8, 8}, red()}});
  InputMapping m;
  make_blob(img, o_, {32, 32}, &m);
  EXPECT_DOUBLE_EQ(m.scale_x, 0.5);
  EXPECT_DOUBLE_EQ(m.pad_y, 8.0);
  const auto found = detect(img);
  ASSERT_EQ(found.size(), 1u);
  expect_box(found[0], {8, 8, 32, 16}, "car");
  // Stretched, the same patch spans two cells of the input.
  o_.letterbox = false;
  EXPECT_EQ(detect(img).size(), 2u);
}

TEST_F(TinyNetwork, ClassFilterKeepsTheNamedClasses) {
  const cv::Mat img = patch_image({32, 32}, {{{10, 18, 4, 4}, red()}, {{26, 2, 4, 4}, blue()}});
  o_.keep_classes = "car";
  auto found = detect(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].cls, "car");
  o_.keep_classes = " person ; ";
  found = detect(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].cls, "person");
  // Without a names file the classes are numbered; "car" names none of them.
  o_.keep_classes = "class_1";
  found = Network(files(false), o_).detect(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].cls, "class_1");
  o_.keep_classes = "car";
  const std::string e = load_error(files(false));
  EXPECT_TRUE(has(e, "param 'keep_classes': 'car' is not a class")) << e;
  EXPECT_TRUE(has(e, "class_0, class_1")) << e;
}

TEST_F(TinyNetwork, ScoreThresholdCutsDimPatches) {
  const cv::Mat img = patch_image({32, 32}, {{{10, 18, 4, 4}, red(150)}});
  const double s = test::tiny_score(150);  // 0.73
  o_.score_threshold = s - 0.02;
  auto found = detect(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].score, s, 2e-3);
  o_.score_threshold = s + 0.02;
  EXPECT_TRUE(detect(img).empty());
}

TEST_F(TinyNetwork, NmsIsPerClassAndKeepsTheBetterBox) {
  // Neighbouring cells: boxes [4, 16) and [12, 24) overlap by IoU 0.2.
  const cv::Mat two_cars = patch_image({32, 32}, {{{10, 18, 4, 4}, red(180)}, {{18, 18, 4, 4}, red()}});
  o_.nms_iou = 0.45;
  EXPECT_EQ(detect(two_cars).size(), 2u);
  o_.nms_iou = 0.1;
  auto found = detect(two_cars);
  ASSERT_EQ(found.size(), 1u);
  expect_box(found[0], {12, 20, 24, 24}, "car");  // the brighter one
  const cv::Mat car_and_person = patch_image({32, 32}, {{{10, 18, 4, 4}, red()}, {{18, 18, 4, 4}, blue()}});
  EXPECT_EQ(detect(car_and_person).size(), 2u);
}

TEST_F(TinyNetwork, MaxDetectionsKeepsTheBest) {
  const cv::Mat img = patch_image({32, 32}, {{{2, 2, 4, 4}, red(200)}, {{18, 18, 4, 4}, red()}});
  o_.max_detections = 1;
  const auto found = detect(img);
  ASSERT_EQ(found.size(), 1u);
  expect_box(found[0], {12, 20, 24, 24}, "car");
}

TEST_F(TinyNetwork, EmptyImagesGiveNoBoxes) {
  for (const cv::Scalar& c : {cv::Scalar::all(0), cv::Scalar::all(255), cv::Scalar::all(114)}) {
    EXPECT_TRUE(detect(cv::Mat(48, 64, CV_8UC3, c)).empty());
    o_.letterbox = !o_.letterbox;
    EXPECT_TRUE(detect(cv::Mat(48, 64, CV_8UC3, c)).empty());
  }
  EXPECT_TRUE(detect(cv::Mat(20, 30, CV_8UC1, cv::Scalar(0))).empty());  // grey images are widened
}

TEST_F(TinyNetwork, MissingFilesAreNamed) {
  NetworkFiles f = files();
  f.weights = tmp_ / "nope.weights";
  EXPECT_TRUE(has(load_error(f), "param 'weights': no file " + f.weights.string())) << load_error(f);
  f = files();
  f.config.clear();
  EXPECT_TRUE(has(load_error(f), "param 'config' is empty")) << load_error(f);
  f = files();
  f.weights.clear();
  EXPECT_TRUE(has(load_error(f), "param 'weights' is empty")) << load_error(f);
  f = files();
  f.classes = tmp_ / "none.names";
  EXPECT_TRUE(has(load_error(f), "param 'classes': cannot read")) << load_error(f);
  f = files();
  f.weights = tmp_ / "net.pt";
  std::ofstream(f.weights) << "x";
  EXPECT_TRUE(has(load_error(f), "neither a Darknet .weights nor an .onnx")) << load_error(f);
}

TEST_F(TinyNetwork, TruncatedOrOversizedWeightsAreRefused) {
  const auto full = std::filesystem::file_size(net_.weights);
  std::filesystem::resize_file(net_.weights, full - 8);
  std::string e = load_error(files());
  EXPECT_TRUE(has(e, "param 'weights'") && has(e, "truncated")) << e;
  std::filesystem::resize_file(net_.weights, 10);
  e = load_error(files());
  EXPECT_TRUE(has(e, "too short for a Darknet header")) << e;
  test::write_darknet_weights(net_.weights, test::tiny_darknet_floats());
  std::ofstream(net_.weights, std::ios::app | std::ios::binary) << "more";
  e = load_error(files());
  EXPECT_TRUE(has(e, "another cfg")) << e;
}

TEST_F(TinyNetwork, CorruptNetworksAreNamed) {
  std::ofstream(net_.cfg) << "hello world\n\x01\x02 [[[ nonsense\n";
  std::string e = load_error(files());
  EXPECT_TRUE(has(e, "OpenCV cannot read the Darknet network") && has(e, net_.cfg.string())) << e;
  // A [yolo] layer whose classes do not fit the conv's filters fails the
  // check pass at load, not the first view.
  std::string cfg = test::tiny_darknet_cfg();
  cfg.replace(cfg.find("classes=2"), 9, "classes=3");
  std::ofstream(net_.cfg) << cfg;
  e = load_error(files());
  EXPECT_TRUE(has(e, "fails on a 32x32 input")) << e;
  const auto onnx = tmp_ / "bad.onnx";
  std::ofstream(onnx) << "not a protobuf";
  NetworkFiles f;
  f.weights = onnx;
  e = load_error(f);
  EXPECT_TRUE(has(e, "OpenCV cannot read the ONNX network") && has(e, onnx.string())) << e;
}

TEST_F(TinyNetwork, ClassNamesMustFitTheNetwork) {
  std::ofstream(net_.classes) << "car\nperson\ntruck\n";
  std::string e = load_error(files());
  EXPECT_TRUE(has(e, "names 3 classes, but the Darknet network") && has(e, "outputs 2")) << e;
  std::ofstream(net_.classes) << "\n\n";
  e = load_error(files());
  EXPECT_TRUE(has(e, "param 'classes'") && has(e, "is empty")) << e;
}

TEST(ClassNames, BlankLinesAndSeparators) {
  test::TempDir tmp;
  std::ofstream(tmp / "n.names") << "car\r\n\nbus \n\n";
  EXPECT_EQ(read_class_names(tmp / "n.names", "param 'classes'"), (std::vector<std::string>{"car", "class_1", "bus"}));
  EXPECT_EQ(split_names(" car;;truck ; "), (std::vector<std::string>{"car", "truck"}));
  EXPECT_TRUE(split_names("").empty());
}
