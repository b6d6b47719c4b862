// The learned depth correction's pieces: the input planes are the
// documented cues, an untrained refiner is the identity, two training steps
// on a tiny set lower its loss, and the model file round-trips while a
// damaged or mismatched one is refused by name.
#include "ibrflow/depth_learn/refiner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <unistd.h>

using namespace ibrflow;
using namespace ibrflow::depth_learn;
namespace fs = std::filesystem;

namespace {

// An ibr.depth.errors map: depth 4 everywhere but a 'missing occluder'
// square whose search found depth 2 in front.
cv::Mat errors_map(int w, int h) {
  cv::Mat m = cv::Mat(h, w * 9, CV_32F, cv::Scalar(-1)).reshape(9);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* e = m.ptr<float>(y) + static_cast<std::ptrdiff_t>(x) * 9;
      const bool square = x >= w / 4 && x < w / 2 && y >= h / 4 && y < h / 2;
      e[0] = square ? 1.0f : 0.0f;
      e[1] = square ? 0.1f : 0.001f;
      e[3] = 3;
      e[4] = 4;
      if (square) e[5] = 0.002f, e[6] = 2.0f;
    }
  return m;
}

cv::Mat colours(int w, int h) {
  cv::Mat c(h, w, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(c, cv::RNG::UNIFORM, 0, 256);
  return c;
}

// The truth: the square is at depth 2, the rest right.
cv::Mat truth(int w, int h) {
  cv::Mat t(h, w, CV_32F, cv::Scalar(4));
  t(cv::Rect(w / 4, h / 4, w / 4, h / 4)).setTo(2);
  return t;
}

std::vector<Example> tiny_set() {
  std::vector<Example> ex;
  for (int k = 0; k < 2; ++k) {
    const cv::Mat e = errors_map(32, 32);
    cv::Mat depth;
    cv::extractChannel(e, depth, 4);
    ex.push_back({network_input(colours(32, 32), e), log_ratio_target(depth, truth(32, 32))});
  }
  return ex;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ibrflow_refiner_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(DepthRefiner, NetworkInputPlanesAreTheDocumentedCues) {
  cv::Mat e = errors_map(16, 12);
  e.ptr<float>(0)[4] = 0;                              // pixel (0, 0): no depth
  cv::Mat c(12, 16, CV_8UC3, cv::Scalar(255, 0, 51));  // BGR
  const cv::Mat in = network_input(c, e);
  ASSERT_EQ(in.type(), CV_32FC(kInputChannels));
  const float* none = in.ptr<float>(0);
  EXPECT_NEAR(none[0], 0.2 - 0.5, 1e-6) << "red first";
  EXPECT_NEAR(none[2], 0.5, 1e-6);
  for (int k = 3; k < kInputChannels; ++k) EXPECT_EQ(none[k], 0) << "no depth: no cue " << k;
  const float* sq = in.ptr<float>(4) + 5 * kInputChannels;  // in the square
  EXPECT_NEAR(sq[3], 0, 1e-6) << "log depth minus the view's median";
  EXPECT_EQ(sq[4], 1);
  EXPECT_NEAR(sq[5], 1 - std::exp(-0.1 / 0.05), 1e-6);
  EXPECT_NEAR(sq[6], std::log(0.5), 1e-6) << "log(front_z / depth)";
  EXPECT_EQ(sq[7], 0) << "no search behind";
  EXPECT_EQ(sq[8], 1) << "missing occluder";
  EXPECT_EQ(sq[9], 0);
  EXPECT_THROW(network_input(c, cv::Mat(12, 16, CV_32FC(5))), std::invalid_argument) << "5 channels";
  EXPECT_THROW(network_input(cv::Mat(6, 8, CV_8UC3), e), std::invalid_argument) << "colour of another size";
}

TEST(DepthRefiner, TargetsAreTheLogRatioAndNaNWithoutDepthOrTruth) {
  cv::Mat depth(2, 2, CV_32F, cv::Scalar(2)), t(4, 4, CV_32F, cv::Scalar(4));
  depth.at<float>(0, 1) = 0;
  t.at<float>(3, 3) = 0;  // under the centre of pixel (1, 1)
  const cv::Mat r = log_ratio_target(depth, t);
  EXPECT_NEAR(r.at<float>(0, 0), std::log(2.0), 1e-6);
  EXPECT_TRUE(std::isnan(r.at<float>(0, 1)));
  EXPECT_TRUE(std::isnan(r.at<float>(1, 1)));
  const cv::Mat a = apply_log_ratio(depth, cv::Mat(2, 2, CV_32F, cv::Scalar(std::log(1.5))));
  EXPECT_NEAR(a.at<float>(0, 0), 3.0, 1e-5);
  EXPECT_EQ(a.at<float>(0, 1), 0) << "no depth stays none";
}

TEST(DepthRefiner, AnUntrainedRefinerChangesNothing) {
  const DepthRefiner r(8, 3);
  const std::vector<Example> ex = tiny_set();
  const cv::Mat delta = r.predict(ex[0].input);
  EXPECT_EQ(cv::countNonZero(delta != 0), 0);
  EXPECT_THROW(r.predict(cv::Mat(8, 8, CV_32FC3)), std::invalid_argument);
  EXPECT_THROW(DepthRefiner(1, 0), std::invalid_argument);
}

TEST(DepthRefiner, TwoStepsOnATinySetLowerTheLoss) {
  DepthRefiner r(8, 1);
  const std::vector<Example> ex = tiny_set();
  const double before = r.loss(ex);
  TrainOptions o;
  o.steps = 2, o.batch = 2, o.crop = 32, o.learning_rate = 1e-2;
  const TrainRecord rec = r.train(ex, o);
  const double after = r.loss(ex);
  std::printf("loss %.5f -> %.5f\n", before, after);
  ASSERT_EQ(rec.loss.size(), 2U);
  EXPECT_GT(before, 0.01) << "the square is off by log 2";
  EXPECT_LT(after, before);
  std::vector<Example> unscored = ex;
  for (auto& e : unscored) e.target.setTo(std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(r.train(unscored, o), std::invalid_argument) << "no pixel with truth";
  o.crop = 64;
  EXPECT_THROW(r.train(ex, o), std::invalid_argument) << "crops larger than every example";
}

TEST(DepthRefiner, TheModelFileRoundTripsAndADamagedOneIsRefusedByName) {
  DepthRefiner r(8, 2);
  const std::vector<Example> ex = tiny_set();
  TrainOptions o;
  o.steps = 3, o.batch = 2, o.crop = 32;
  r.train(ex, o);
  const fs::path dir = temp_dir("roundtrip");
  const fs::path file = dir / "refiner.pt";
  r.save(file);
  EXPECT_FALSE(fs::exists(file.string() + ".partial"));
  const DepthRefiner back = DepthRefiner::load(file, 8);
  const cv::Mat a = r.predict(ex[0].input), b = back.predict(ex[0].input);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "the same predictions";
  EXPECT_GT(cv::norm(a, cv::NORM_INF), 0) << "a trained refiner moves the square";
  try {
    DepthRefiner::load(file, 16);
    ADD_FAILURE() << "a 16-channel network read an 8-channel file";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("refiner.pt"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "bad.pt") << "not a torch archive";
  try {
    DepthRefiner::load(dir / "bad.pt", 8);
    ADD_FAILURE() << "a text file was read as a model";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.pt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(DepthRefiner::load(dir / "absent.pt", 8), data::DataError);
  fs::remove_all(dir);
}
