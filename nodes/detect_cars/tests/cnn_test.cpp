// The CNN detector's layout and files: its responses line up with the HOG
// filters' (one value per window, `border` cells past the image), a written
// model reads back to the same responses, and a damaged one is refused by
// name.
#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/detect_cars/cnn.h"
#include "../cnn_net.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::detect_cars;
namespace fs = std::filesystem;

namespace {

std::vector<Component> two_components() {
  Component side, front;
  side.name = "side", side.rows = 4, side.cols = 12, side.pad = 1;
  front.name = "front", front.rows = 4, front.cols = 5, front.pad = 1;
  return {side, front};
}

cv::Mat noise(cv::Size s, int seed) {
  cv::Mat m(s, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ibrflow_cnn_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

DetectorModel model_with(std::shared_ptr<CnnNet> net) {
  DetectorModel m;
  m.kind = "cnn";
  m.components = two_components();
  m.cnn = std::move(net);
  return m;
}

}  // namespace

TEST(Cnn, ResponsesHaveTheHogFiltersLayout) {
  const auto comps = two_components();
  const auto net = make_cnn(8, comps, 1);
  const cv::Mat img = noise({200, 120}, 1);  // 25 x 15 cells
  for (int border : {0, 3}) {
    const auto r = cnn_responses(*net, img, border);
    ASSERT_EQ(r.size(), comps.size());
    for (std::size_t k = 0; k < comps.size(); ++k) {
      EXPECT_EQ(r[k].rows, 15 + 2 * border - comps[k].filter_rows() + 1);
      EXPECT_EQ(r[k].cols, 25 + 2 * border - comps[k].filter_cols() + 1);
      double lo, hi;
      cv::minMaxLoc(r[k], &lo, &hi);
      EXPECT_TRUE(std::isfinite(lo) && std::isfinite(hi));
    }
  }
  // An image smaller than a window: no response for that component, no throw.
  const auto small = cnn_responses(*net, noise({64, 48}, 2), 0);  // 8 x 6 cells
  EXPECT_TRUE(small[0].empty());
  EXPECT_FALSE(small[1].empty());
}

TEST(Cnn, WrittenModelReadsBackToTheSameResponses) {
  const fs::path dir = temp_dir("roundtrip");
  const DetectorModel m = model_with(make_cnn(8, two_components(), 7));
  ArtifactWriter w(dir / "model", DataType::TrainedModel);
  write_detector(w, m);
  const Artifact a = w.finish();
  const DetectorModel back = read_detector(a);
  EXPECT_EQ(back.kind, "cnn");
  ASSERT_TRUE(back.cnn);
  ASSERT_EQ(back.components.size(), 2u);
  const cv::Mat img = noise({160, 96}, 3);
  const auto r0 = cnn_responses(*m.cnn, img, 2), r1 = cnn_responses(*back.cnn, img, 2);
  for (std::size_t k = 0; k < r0.size(); ++k) EXPECT_EQ(cv::norm(r0[k], r1[k], cv::NORM_INF), 0.0);
  // Another seed is another network: the comparison above can fail.
  const auto other = cnn_responses(*make_cnn(8, two_components(), 8), img, 2);
  EXPECT_GT(cv::norm(r0[0], other[0], cv::NORM_INF), 0.0);
  // detect() runs a CNN model and maps its boxes into the image.
  DetectOptions o;
  o.raw = true;
  o.raw_threshold = -1e9;
  o.min_height_px = 32;
  const auto boxes = detect(noise({320, 240}, 4), back, o);
  ASSERT_FALSE(boxes.empty());
  for (const auto& b : boxes) EXPECT_TRUE(b.box.x0 >= 0 && b.box.x1 <= 320 && b.box.y0 >= 0 && b.box.y1 <= 240);
  fs::remove_all(dir);
}

TEST(Cnn, DamagedOrMismatchedWeightsAreRefusedByName) {
  const fs::path dir = temp_dir("damaged");
  {
    ArtifactWriter w(dir / "model", DataType::TrainedModel);
    write_detector(w, model_with(make_cnn(8, two_components(), 7)));
    w.finish();
  }
  // Weights of a narrower network than model.json says.
  {
    ArtifactWriter w(dir / "narrow", DataType::TrainedModel);
    write_detector(w, model_with(make_cnn(4, two_components(), 7)));
    w.finish();
    std::ifstream in(dir / "narrow/cnn.pt", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ArtifactWriter v(dir / "mismatch", DataType::TrainedModel);
    write_detector(v, model_with(make_cnn(8, two_components(), 7)));
    std::ofstream(v.path("cnn.pt"), std::ios::binary | std::ios::trunc) << bytes;
    const Artifact a = v.finish();
    try {
      read_detector(a);
      FAIL() << "weights of another width were read";
    } catch (const data::DataError& e) {
      EXPECT_NE(std::string(e.what()).find("cnn.pt"), std::string::npos) << e.what();
    }
  }
  // Garbage bytes.
  {
    ArtifactWriter v(dir / "garbage", DataType::TrainedModel);
    write_detector(v, model_with(make_cnn(8, two_components(), 7)));
    std::ofstream(v.path("cnn.pt"), std::ios::binary | std::ios::trunc) << "not a network";
    const Artifact a = v.finish();
    EXPECT_THROW(read_detector(a), data::DataError);
  }
  fs::remove_all(dir);
}

TEST(Cnn, StepSizeFallsAlongACosineToItsFloor) {
  EXPECT_DOUBLE_EQ(cosine_step(2e-3, 0.05, 0.0), 2e-3);
  EXPECT_NEAR(cosine_step(2e-3, 0.05, 0.5), 2e-3 * 0.525, 1e-15);
  EXPECT_NEAR(cosine_step(2e-3, 0.05, 1.0), 1e-4, 1e-15);
  EXPECT_NEAR(cosine_step(2e-3, 0.05, 7.0), 1e-4, 1e-15);  // past the stage: the floor
  EXPECT_DOUBLE_EQ(cosine_step(2e-3, 1.0, 0.7), 2e-3);     // floor 1: constant
  double last = 1;
  for (int i = 0; i <= 20; ++i) {
    const double lr = cosine_step(1.0, 0.0, i / 20.0);
    EXPECT_LE(lr, last);
    last = lr;
  }
}

TEST(Cnn, WeightAverageFollowsTheStepsAndSwapsBack) {
  const auto comps = two_components();
  auto net = make_cnn(4, comps, 3);
  std::vector<torch::Tensor> start;
  for (const auto& p : net->parameters()) start.push_back(p.detach().clone());
  WeightAverage avg(*net, 0.5);
  // The first updates follow the steps more closely than the decay says.
  const double d0 = WeightAverage::decay_at(0.5, 0), d1 = WeightAverage::decay_at(0.5, 1);
  EXPECT_DOUBLE_EQ(d0, 0.1);
  EXPECT_DOUBLE_EQ(d1, 2.0 / 11);
  EXPECT_DOUBLE_EQ(WeightAverage::decay_at(0.5, 1000), 0.5);
  torch::NoGradGuard ng;
  for (auto& p : net->parameters()) p.fill_(1.0);
  avg.update();
  for (auto& p : net->parameters()) p.fill_(3.0);
  avg.update();
  avg.swap();
  const auto params = net->parameters();
  for (std::size_t i = 0; i < params.size(); ++i)
    EXPECT_TRUE(torch::allclose(params[i], d1 * (d0 * start[i] + (1 - d0) * 1.0) + (1 - d1) * 3.0)) << "tensor " << i;
  avg.swap();
  for (const auto& p : net->parameters()) EXPECT_TRUE(torch::allclose(p, torch::full_like(p, 3.0)));
}
