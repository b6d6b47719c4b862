// ibr.detect.train + ibr.detect.cars end to end on procedural cars: the
// detector trained from a database of car meshes finds a car of the
// database placed in a street it never saw, at the true box; bad inputs.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/detect_cars/detector.h"
#include "ibrflow/detect_cars/nodes.h"
#include "ibrflow/detect_cars/train.h"
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/street_obj.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <iostream>

using namespace ibrflow;
namespace fs = std::filesystem;

namespace {

json scene_params(const fs::path& street, const std::string& cars) {
  return {{"scene_mesh", street.string()}, {"cars", cars},           {"views", 10},
          {"heldout_every", 10},           {"width", 320},           {"height", 240},
          {"path_start", {-3, -4, 0}},     {"path_end", {3, -4, 0}}, {"look_dir", {0, 1, -0.05}},
          {"camera_height", 1.5},          {"mvs_samples", 0.01},    {"car_offset", 10.0}};
}

json train_params() {
  return {{"street_backgrounds", 4}, {"clutter_backgrounds", 12}, {"background_width", 320}, {"background_height", 240},
          {"negatives", 2000},       {"mining_rounds", 2},        {"samples_per_render", 1}};
}

// A street the detector never trained on: smooth noise under thin joints,
// like plaster and paving.
Graph chain(const fs::path& dir, const std::string& cars) {
  Graph g;
  g.id = "detect";
  g.base_dir = dir;
  g.nodes = {test::node("db", "ibr.cad.database", {{"models", (dir / "cars").string()}, {"size", 96}}),
             test::node("train", "ibr.detect.train", train_params()),
             test::node("street", "ibr.scene.assets", scene_params(test::write_street_obj(dir, {11, 11, true}), cars)),
             test::node("det", "ibr.detect.cars")};
  g.links = {test::link("db.database -> train.database"), test::link("train.model -> det.model"),
             test::link("street.scene -> det.scene")};
  return g;
}

void register_all(Registry& r) {
  register_cad_database_nodes(r);
  register_detect_cars_nodes(r);
  register_scene_assets_nodes(r);
}

}  // namespace

TEST(Nodes, DefaultsAreTheParamsStructs) {
  test::Runtime rt;
  register_all(rt.registry());
  test::expect_struct_defaults(rt.registry(), "ibr.detect.train", detect_cars::train_param_table());
  test::expect_struct_defaults(rt.registry(), "ibr.detect.cars", detect_cars::detect_param_table());
}

// The car must be the detector's best box wherever it is seen whole; the
// boxes on the street around it are counted and printed: a lightly trained
// detector (the test's settings) ranks well but is not yet precise at its
// calibrated threshold on a texture it never saw.
void expect_finds_the_car(const json& train, int max_other_boxes) {
  test::Runtime rt;
  register_all(rt.registry());
  const auto shapes = cad_database::procedural_car_shapes();
  for (int i : {0, 2, 3}) cad_database::write_procedural_car(rt.dir() / "cars", shapes[static_cast<std::size_t>(i)]);
  Graph g = chain(rt.dir(), (rt.dir() / "cars/sedan/model.obj").string());
  g.nodes[1].params = train;
  const RunResult r = rt.run(g);
  for (const auto& n : r.nodes) ASSERT_TRUE(n.error.empty()) << n.node << ": " << n.error;
  const data::Detections det = data::read_detections(rt.output(r, "det", "detections"));
  const data::TruthObjects truth = data::read_truth_objects(rt.output(r, "street", "truth"));
  ASSERT_EQ(truth.objects.size(), 1u);
  int cars = 0, top_is_car = 0, found = 0, false_positives = 0;
  for (const auto& v : det.views) {
    const auto& t = truth.views.at(v.view);
    for (const auto& b : v.boxes) false_positives += t.empty() || data::iou(b.box, t[0].box) < 0.5;
    if (t.empty() || t[0].pixels < 400 || t[0].truncated) continue;
    ++cars;
    double best = 0;
    for (const auto& b : v.boxes) best = std::max(best, data::iou(b.box, t[0].box));
    found += best >= 0.5;
    top_is_car += !v.boxes.empty() && data::iou(v.boxes.front().box, t[0].box) >= 0.5;
  }
  std::cout << "found " << found << "/" << cars << " cars, the best box in " << top_is_car << ", " << false_positives
            << " other boxes in " << det.views.size() << " views; " << det.info.dump() << '\n';
  ASSERT_GE(cars, 5);
  EXPECT_EQ(found, cars);
  EXPECT_GE(top_is_car, cars - 1);
  EXPECT_LE(false_positives, max_other_boxes);
  for (const auto& v : det.views)
    for (const auto& b : v.boxes) {
      EXPECT_TRUE(b.box.x0 >= 0 && b.box.x1 <= v.width && b.box.y0 >= 0 && b.box.y1 <= v.height);
      EXPECT_TRUE(b.score >= 0.5 && b.score <= 1.0) << b.score;
      EXPECT_GE(b.component, 0);
    }
}

TEST(Nodes, TrainedDetectorFindsADatabaseCarInAStreetItNeverSaw) { expect_finds_the_car(train_params(), 1000); }

TEST(Nodes, TrainedCnnDetectorFindsADatabaseCarInAStreetItNeverSaw) {
  json p = train_params();
  p["classifier"] = "cnn";
  p["negatives"] = 1000;
  p["cnn_channels"] = 16;
  p["cnn_epochs"] = 4;
  p["cnn_mining_epochs"] = 2;
  p["mining_rounds"] = 1;
  p["samples_per_render"] = 2;
  // Where the HOG filters of the same training leave some 90 boxes on the
  // street, the CNN must be precise too.
  expect_finds_the_car(p, 9);
}

TEST(Nodes, UnlinkedModelAndNoBackgroundsAreClearErrors) {
  test::Runtime rt;
  register_all(rt.registry());
  cad_database::write_procedural_car(rt.dir() / "cars", cad_database::procedural_car_shapes()[0]);
  Graph g = chain(rt.dir(), "");
  g.links.erase(g.links.begin() + 1);  // train.model -> det.model
  RunResult r = rt.run(g, {"det"});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("det")->error.find("input 'model' is not linked"), std::string::npos) << r.find("det")->error;

  Graph t = chain(rt.dir(), "");
  t.nodes[1].params["street_backgrounds"] = 0;
  t.nodes[1].params["clutter_backgrounds"] = 0;
  r = rt.run(t, {"train"});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("train")->error.find("no backgrounds"), std::string::npos) << r.find("train")->error;
  // Car-free views linked as backgrounds are enough.
  Graph linked = t;
  linked.links.push_back(test::link("street.scene -> train.backgrounds"));
  r = rt.run(linked, {"train"});
  EXPECT_TRUE(r.ok()) << r.find("train")->error;
  t.nodes[1].params["backgrounds"] = (rt.dir() / "nowhere").string();
  try {
    r = rt.run(t, {"train"});
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.find("train")->error.find("nowhere"), std::string::npos) << r.find("train")->error;
  } catch (const std::exception& e) {  // refused before it runs, while its inputs are hashed
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
}

// A car of a rendered view fills the patch's object cells, whatever its
// size; past the image the patch is border grey.
TEST(Train, ExamplePatchPutsTheBoxOnTheObjectCells) {
  detect_cars::Component c;
  c.rows = 4, c.cols = 10, c.pad = 1;
  cv::Mat img(300, 400, CV_8UC3, cv::Scalar(0, 200, 0));
  const data::Box box{0, 100, 250, 200};  // touches the left border
  img(cv::Rect(0, 100, 250, 100)).setTo(cv::Scalar(0, 0, 255));
  cv::RNG rng(3);
  for (int i = 0; i < 8; ++i) {
    const cv::Mat p = detect_cars::example_patch(img, box, c, 8, rng);
    ASSERT_EQ(p.size(), cv::Size((c.filter_cols() + 2) * 8, (c.filter_rows() + 2) * 8));
    // The middle of the object cells is the car; the margin rows are not.
    const cv::Vec3b mid = p.at<cv::Vec3b>(p.rows / 2, p.cols / 2);
    EXPECT_GT(mid[2], 200) << "sample " << i;
    EXPECT_LT(mid[1], 50);
    const cv::Vec3b top = p.at<cv::Vec3b>(2, p.cols / 2);
    EXPECT_GT(top[1], 150) << "sample " << i;
    // Left of the image (mirrored or not, one side is past the border).
    const cv::Vec3b l = p.at<cv::Vec3b>(p.rows / 2, 1), r = p.at<cv::Vec3b>(p.rows / 2, p.cols - 2);
    EXPECT_TRUE(l == cv::Vec3b(128, 128, 128) || r == cv::Vec3b(128, 128, 128)) << l << " " << r;
  }
}

// Rendered views with cars train the detector too; without their truth
// they are refused by name.
TEST(Nodes, ExamplesGivePositivesAndNeedTheirTruth) {
  test::Runtime rt;
  register_all(rt.registry());
  const auto shapes = cad_database::procedural_car_shapes();
  for (int i : {0, 2}) cad_database::write_procedural_car(rt.dir() / "cars", shapes[static_cast<std::size_t>(i)]);
  Graph g = chain(rt.dir(), "");
  fs::create_directories(rt.dir() / "ex");
  json ex = scene_params(test::write_street_obj(rt.dir() / "ex", {11, 5, false}),
                         (rt.dir() / "cars/sedan/model.obj").string());
  ex["seed"] = 7;
  g.nodes.push_back(test::node("ex", "ibr.scene.assets", ex));
  g.nodes[1].params["mining_rounds"] = 0;
  g.links.push_back(test::link("ex.scene -> train.examples"));
  RunResult r = rt.run(g, {"train"});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("train")->error.find("'examples_truth' is not linked"), std::string::npos) << r.find("train")->error;
  g.links.push_back(test::link("ex.truth -> train.examples_truth"));
  r = rt.run(g, {"train"});
  ASSERT_TRUE(r.ok()) << r.find("train")->error;
  const detect_cars::DetectorModel m = detect_cars::read_detector(rt.output(r, "train", "model"));
  EXPECT_EQ(m.training.at("example_views").get<int>(), 9);  // 10 views, one held out
  int positives = 0;
  for (const auto& c : m.training.at("components")) positives += c.at("positives").get<int>();
  // 3 components x 108 renders of 2 models, one sample each, and the
  // example cars' 16 samples each on top.
  EXPECT_GT(positives, 2 * 108 + 16 * 3) << m.training.dump();
}
