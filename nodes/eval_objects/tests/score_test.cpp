// The scoring functions on constructed cases with known answers.
#include "ibrflow/eval_objects/score.h"

#include "objects_fixture.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::eval_objects;

namespace {

data::Box box(double x0, double y0, double w, double h) { return {x0, y0, x0 + w, y0 + h}; }

data::TruthObjectView gt(int id, const data::Box& b, long pixels = 5000) {
  data::TruthObjectView v;
  v.id = id;
  v.box = v.amodal = b;
  v.pixels = pixels;
  return v;
}

data::Detection det(const data::Box& b, double score, int object = -1, bool inferred = false) {
  data::Detection d;
  d.box = b;
  d.score = score;
  d.object = object;
  d.inferred = inferred;
  return d;
}

// One view "v" holding `cars` (ids 1..) and `boxes`.
struct OneView {
  data::TruthObjects truth;
  data::Detections dets;
  OneView(std::vector<data::TruthObjectView> cars, std::vector<data::Detection> boxes) {
    for (const auto& c : cars) {
      data::TruthObject o;
      o.id = c.id;
      truth.objects.push_back(o);
    }
    truth.views["v"] = std::move(cars);
    data::ViewDetections v;
    v.view = "v";
    v.boxes = std::move(boxes);
    dets.views.push_back(v);
  }
  DetectionScore score(const EvalObjectsOptions& o = {}) const { return score_detections(truth, dets, o); }
};

const data::Box A = box(10, 10, 40, 30), B = box(100, 10, 40, 30), C = box(200, 10, 40, 30);

}  // namespace

TEST(AveragePrecision, VocAllPointValues) {
  EXPECT_DOUBLE_EQ(*average_precision({{0.9, true}, {0.8, true}}, 2), 1.0);
  // A false positive ranked first: precision 1/2 at recall 1/2, 2/3 at recall 1.
  EXPECT_NEAR(*average_precision({{0.9, false}, {0.8, true}, {0.7, true}}, 2), 2.0 / 3.0, 1e-12);
  // Ranked last it costs nothing: the envelope is 1 up to full recall.
  EXPECT_DOUBLE_EQ(*average_precision({{0.9, true}, {0.8, true}, {0.1, false}}, 2), 1.0);
  // Two of three found, both first: recall stops at 2/3.
  EXPECT_NEAR(*average_precision({{0.9, true}, {0.8, true}}, 3), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(*average_precision({}, 2), 0.0);
  EXPECT_FALSE(average_precision({{0.5, false}}, 0).has_value());
}

TEST(Detections, PerfectBoxesScoreOne) {
  const auto s = OneView({gt(1, A), gt(2, B)}, {det(A, 0.9), det(B, 0.8)}).score();
  EXPECT_DOUBLE_EQ(*s.ap, 1.0);
  EXPECT_DOUBLE_EQ(*s.precision, 1.0);
  EXPECT_DOUBLE_EQ(*s.recall, 1.0);
  ASSERT_EQ(s.views.size(), 1u);
  EXPECT_DOUBLE_EQ(*s.views[0].ap, 1.0);
  EXPECT_TRUE(s.notes.empty());
}

TEST(Detections, FalsePositiveWithTheHighestScore) {
  const auto s = OneView({gt(1, A), gt(2, B)}, {det(C, 0.95), det(A, 0.9), det(B, 0.8)}).score();
  EXPECT_NEAR(*s.ap, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(*s.precision, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(*s.recall, 1.0);
  EXPECT_EQ(s.all.fp, 1);
}

TEST(Detections, MissedCarLowersRecall) {
  const auto s = OneView({gt(1, A), gt(2, B), gt(3, C)}, {det(A, 0.9), det(B, 0.8)}).score();
  EXPECT_NEAR(*s.recall, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(*s.ap, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(*s.precision, 1.0);
}

TEST(Detections, BoxesBelowTheIouAreFalsePositives) {
  // Shifted by half its width: IoU 1/3.
  const auto s = OneView({gt(1, A)}, {det(box(30, 10, 40, 30), 0.9)}).score();
  EXPECT_EQ(s.all.fp, 1);
  EXPECT_DOUBLE_EQ(*s.ap, 0.0);
  EXPECT_DOUBLE_EQ(*s.recall, 0.0);
  EXPECT_EQ(s.all.tp, 0);
  EXPECT_DOUBLE_EQ(*OneView({gt(1, A)}, {det(box(30, 10, 40, 30), 0.9)}).score({.iou = 0.3}).ap, 1.0);
}

TEST(Detections, IgnoredCarsAreNeitherHitNorMiss) {
  // Car 2 has too few pixels, car 3 a box too low; both detected, car 4 (too few pixels) missed.
  const auto s = OneView({gt(1, A), gt(2, B, 100), gt(3, box(200, 10, 40, 10)), gt(4, box(10, 100, 30, 30), 399)},
                         {det(A, 0.5), det(B, 0.9), det(box(200, 10, 40, 10), 0.8)})
                     .score();
  EXPECT_EQ(s.all.positives, 1);
  EXPECT_EQ(s.all.ignored, 3);
  EXPECT_EQ(s.all.tp, 1);
  EXPECT_EQ(s.all.fp, 0);
  EXPECT_DOUBLE_EQ(*s.ap, 1.0);
  EXPECT_DOUBLE_EQ(*s.precision, 1.0);
  EXPECT_DOUBLE_EQ(*s.recall, 1.0);
  // With lower thresholds they count: car 4 is then missed.
  const auto all = OneView({gt(1, A), gt(2, B, 100), gt(3, box(200, 10, 40, 10)), gt(4, box(10, 100, 30, 30), 399)},
                           {det(A, 0.5), det(B, 0.9), det(box(200, 10, 40, 10), 0.8)})
                       .score({.min_pixels = 0, .min_height_px = 0});
  EXPECT_EQ(all.all.positives, 4);
  EXPECT_DOUBLE_EQ(*all.recall, 0.75);
}

TEST(Detections, DuplicatesAreFalsePositives) {
  const auto s = OneView({gt(1, A)}, {det(A, 0.9), det(box(11, 10, 40, 30), 0.8)}).score();
  EXPECT_EQ(s.all.tp, 1);
  EXPECT_EQ(s.all.fp, 1);
  EXPECT_DOUBLE_EQ(*s.precision, 0.5);
  EXPECT_DOUBLE_EQ(*s.ap, 1.0);  // the duplicate ranks below the hit
}

TEST(Detections, InferredBoxesAreScoredApart) {
  const auto s = OneView({gt(1, A), gt(2, B)}, {det(A, 0.9), det(B, 0.0, 3, true), det(C, 0.0, 4, true)}).score();
  EXPECT_EQ(s.all.boxes, 1);
  EXPECT_DOUBLE_EQ(*s.inferred_precision, 0.5);
  EXPECT_DOUBLE_EQ(*s.precision, 1.0);
  EXPECT_DOUBLE_EQ(*s.recall, 0.5);  // the inferred hit does not count for the detector
  EXPECT_FALSE(OneView({gt(1, A)}, {det(A, 0.9)}).score().inferred_precision.has_value());
}

TEST(Detections, AmodalBoxWhenAsked) {
  data::TruthObjectView car = gt(1, box(10, 10, 15, 30));
  car.amodal = A;  // mostly hidden: IoU of the whole car's box with the visible one 0.375
  const OneView v({car}, {det(A, 0.9)});
  EXPECT_DOUBLE_EQ(*v.score().recall, 0.0);
  EXPECT_DOUBLE_EQ(*v.score({.box = "amodal"}).recall, 1.0);
}

TEST(Detections, EmptyInputsGiveClearValues) {
  const auto none = OneView({}, {}).score();
  EXPECT_FALSE(none.ap.has_value());
  EXPECT_FALSE(none.precision.has_value());
  EXPECT_FALSE(none.recall.has_value());
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(none.notes[0].find("no true car and no detection"), std::string::npos);

  const auto missed = OneView({gt(1, A)}, {}).score();
  EXPECT_DOUBLE_EQ(*missed.ap, 0.0);
  EXPECT_DOUBLE_EQ(*missed.recall, 0.0);
  EXPECT_FALSE(missed.precision.has_value());

  const auto only_fp = OneView({}, {det(A, 0.9)}).score();
  EXPECT_FALSE(only_fp.ap.has_value());
  EXPECT_DOUBLE_EQ(*only_fp.precision, 0.0);

  // A view the truth lacks is left out, with a note.
  OneView stray({gt(1, A)}, {det(A, 0.9)});
  data::ViewDetections extra;
  extra.view = "elsewhere";
  extra.boxes.push_back(det(B, 0.99));
  stray.dets.views.push_back(extra);
  const auto s = stray.score();
  EXPECT_EQ(s.views.size(), 1u);
  EXPECT_DOUBLE_EQ(*s.ap, 1.0);
  ASSERT_EQ(s.notes.size(), 1u);
  EXPECT_NE(s.notes[0].find("'elsewhere'"), std::string::npos);
}

TEST(MatchCars, MajorityOverViewsOneObjectPerCar) {
  using test::StreetCar;
  std::vector<StreetCar> cars(2);
  cars[0].model_to_world = test::pose({-3, 0, 0});
  cars[1].id = 2, cars[1].model_to_world = test::pose({3, 0, 0});
  const data::TruthObjects t = test::street_truth(cars, 3);
  data::Detections d = test::perfect_detections(t, 3);
  // In one view car 1's box belongs to object 7: two views out of three still say 101.
  for (auto& b : d.views[0].boxes)
    if (b.object == 101) b.object = 7;
  auto m = match_cars(t, d, {});
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].object, 101);
  EXPECT_EQ(m[0].votes, 2);
  EXPECT_EQ(m[1].object, 102);
  // One object merging both cars finds only one of them.
  for (auto& v : d.views)
    for (auto& b : v.boxes) b.object = 5;
  m = match_cars(t, d, {});
  EXPECT_EQ((m[0].object == 5) + (m[1].object == 5), 1);
}

TEST(Pose, ErrorsOfKnownOffsets) {
  const Eigen::Matrix4d truth = test::pose({1, 2, 0}, 30, 1.25);
  EXPECT_NEAR(rotation_error_deg(test::pose({1, 2, 0}, 37, 1.25), truth), 7.0, 1e-9);
  EXPECT_NEAR(rotation_error_deg(test::pose({1, 2, 0}, 210, 2.0), truth), 180.0, 1e-6);
  EXPECT_NEAR(similarity_scale(truth), 1.25, 1e-12);
  EXPECT_NEAR(rotation_error_deg(truth, truth), 0.0, 1e-6);
}

TEST(Pose, DimensionErrors) {
  EXPECT_NEAR(*dims_error_pct({4.4, 1.8, 1.2}, {4.0, 1.8, 1.5}), 20.0, 1e-9);
  EXPECT_NEAR(*dims_error_pct({4.0, 1.8, 1.5}, {4.0, 1.8, 1.5}), 0.0, 1e-12);
  EXPECT_FALSE(dims_error_pct({4, 2, 1}, {4, 0, 1}).has_value());
}

TEST(Pose, ProjectedBoxIsClippedAndSkipsPointsBehind) {
  data::Camera cam;
  cam.width = 100, cam.height = 80;
  cam.fx = cam.fy = 100, cam.cx = 50, cam.cy = 40;
  const std::vector<Eigen::Vector3d> v = {{-1, -1, 10}, {1, 1, 10}, {0, 0, -5}};
  const auto b = projected_box(v, Eigen::Matrix4d::Identity(), cam);
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(b->x0, 40, 1e-9);
  EXPECT_NEAR(b->x1, 60, 1e-9);
  EXPECT_NEAR(b->y0, 30, 1e-9);
  EXPECT_NEAR(b->y1, 50, 1e-9);
  const auto wide = projected_box({{-10, 0, 5}, {10, 1, 5}}, Eigen::Matrix4d::Identity(), cam);
  ASSERT_TRUE(wide.has_value());
  EXPECT_DOUBLE_EQ(wide->x0, 0);
  EXPECT_DOUBLE_EQ(wide->x1, 100);
  EXPECT_FALSE(projected_box({{0, 0, -1}}, Eigen::Matrix4d::Identity(), cam).has_value());
}

namespace {

// Three cars on the street seen by three views, detected perfectly; sedan and
// van are in the database, the truck (car 3) is held out of it.
struct Street {
  std::vector<test::StreetCar> cars;
  ScoreInputs in;
  std::vector<Eigen::Vector3d> sedan = test::box_vertices({4.0, 1.8, 1.5}), van = test::box_vertices({5, 2, 2}),
                               bus = test::box_vertices({4.4, 1.8, 1.2});
  Street() {
    cars.resize(3);
    cars[0].model_to_world = test::pose({-5, 0, 0}, 0);
    cars[1].id = 2, cars[1].name = "van", cars[1].dims = {5, 2, 2}, cars[1].model_to_world = test::pose({0, 1, 0}, 90);
    cars[2].id = 3, cars[2].name = "truck", cars[2].model_to_world = test::pose({5, 0, 0}, 180);
    in.truth = test::street_truth(cars, 3);
    for (int i = 0; i < 3; ++i) in.cameras[test::street_camera(i).name] = test::street_camera(i);
    in.detections = test::perfect_detections(in.truth, 3);
    in.models =
        std::vector<ModelInfo>{{0, "sedan", {4.0, 1.8, 1.5}}, {1, "van", {5, 2, 2}}, {2, "bus", {4.4, 1.8, 1.2}}};
    in.mesh = [this](int m) -> const std::vector<Eigen::Vector3d>* {
      return m == 0 ? &sedan : m == 1 ? &van : m == 2 ? &bus : nullptr;
    };
    data::ObjectPoses p;
    // Car 1: the sedan, turned by 7 deg about Z and 0.2 m along X (5 % of its length).
    data::ObjectPose a;
    a.object = 101;
    a.ranked = {{0, "sedan", 0.9}, {1, "van", 0.5}};
    a.posed = true, a.model = 0, a.name = "sedan";
    a.model_to_world = test::pose({-4.8, 0, 0}, 7);
    // Car 2: the van ranked second, posed exactly but 10 % too large.
    data::ObjectPose b;
    b.object = 102;
    b.ranked = {{0, "sedan", 0.8}, {1, "van", 0.7}};
    b.posed = true, b.model = 1, b.name = "sedan";
    b.model_to_world = test::pose({0, 1, 0}, 90, 1.1);
    // Car 3: the truck is not in the database; the bus retrieved (20 % too low), turned round.
    data::ObjectPose c;
    c.object = 103;
    c.ranked = {{2, "bus", 0.6}};
    c.posed = true, c.model = 2, c.name = "bus";
    c.model_to_world = test::pose({5, 0, 0}, 0);
    p.objects = {a, b, c};
    in.poses = p;
  }
};

}  // namespace

TEST(ScoreObjects, RetrievalAndPoseOfConstructedErrors) {
  Street st;
  const ObjectsScore s = score_objects(st.in, {});
  EXPECT_DOUBLE_EQ(*s.value("cars"), 3);
  EXPECT_DOUBLE_EQ(*s.value("found"), 3);
  EXPECT_DOUBLE_EQ(*s.value("detection_ap50"), 1.0);
  EXPECT_DOUBLE_EQ(*s.value("retrieval_top1"), 0.5);
  EXPECT_DOUBLE_EQ(*s.value("retrieval_top5"), 1.0);
  EXPECT_NEAR(*s.value("retrieval_dims_error_pct"), 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(*s.value("retrieval_dims_within10"), 0.0);
  // Rotation errors 7, 0, 180: median 7, one flip in three.
  EXPECT_NEAR(*s.value("rotation_error_deg_median"), 7.0, 1e-6);
  EXPECT_NEAR(*s.value("rotation_error_deg_mean"), 187.0 / 3.0, 1e-6);
  EXPECT_NEAR(*s.value("rotation_flip_share"), 1.0 / 3.0, 1e-12);
  // Translations 5 %, 0, 0; scales 0, 10 %, 0.
  EXPECT_NEAR(s.cars[0].translation_pct.value(), 5.0, 1e-9);
  EXPECT_NEAR(*s.value("translation_error_pct_median"), 0.0, 1e-9);
  EXPECT_NEAR(s.cars[1].scale_pct.value(), 10.0, 1e-9);
  EXPECT_NEAR(*s.value("scale_error_pct_median"), 0.0, 1e-9);
  EXPECT_FALSE(s.value("seconds").has_value());
  // The truck posed turned round with a lower box, so its IoU is below 1; the van too large.
  EXPECT_LT(*s.cars[2].posed_box_iou, 1.0);
  EXPECT_LT(*s.cars[1].posed_box_iou, 1.0);
  EXPECT_GT(*s.cars[1].posed_box_iou, 0.7);
  EXPECT_FALSE(s.cars[2].in_database);
  EXPECT_FALSE(s.cars[2].top1.has_value());
  EXPECT_TRUE(*s.cars[1].top5);
  EXPECT_FALSE(s.cars[0].best_view.empty());
  ASSERT_TRUE(s.cars[0].detected_box.has_value());
}

TEST(ScoreObjects, ExactPoseGivesZeroErrorsAndFullBoxOverlap) {
  Street st;
  st.in.poses->objects[0].model_to_world = st.cars[0].model_to_world;
  const ObjectsScore s = score_objects(st.in, {});
  EXPECT_NEAR(*s.cars[0].rotation_deg, 0.0, 1e-6);
  EXPECT_NEAR(*s.cars[0].translation_pct, 0.0, 1e-12);
  EXPECT_NEAR(*s.cars[0].posed_box_iou, 1.0, 1e-9);
}

TEST(ScoreObjects, WithoutPosesOrDatabase) {
  Street st;
  st.in.models.reset();
  st.in.mesh = nullptr;
  ObjectsScore s = score_objects(st.in, {});
  // Without a database every true model is taken to be in it: the truck is a miss.
  EXPECT_NEAR(*s.value("retrieval_top1"), 1.0 / 3.0, 1e-12);
  EXPECT_FALSE(s.value("retrieval_dims_error_pct").has_value());
  EXPECT_FALSE(s.value("posed_box_iou_mean").has_value());
  st.in.poses.reset();
  s = score_objects(st.in, {});
  EXPECT_DOUBLE_EQ(*s.value("found"), 3);
  for (const char* k : {"retrieval_top1", "retrieval_top5", "rotation_error_deg_median", "translation_error_pct_median",
                        "scale_error_pct_median", "rotation_flip_share"})
    EXPECT_FALSE(s.value(k).has_value()) << k;
  EXPECT_FALSE(s.notes.empty());
}

TEST(ScoreObjects, NoCarsNoDetectionsOneView) {
  ScoreInputs in;
  data::ViewDetections v;
  v.view = "view_0";
  in.detections.views.push_back(v);
  in.truth.views["view_0"] = {};
  in.poses = data::ObjectPoses{};
  const ObjectsScore s = score_objects(in, {});
  EXPECT_DOUBLE_EQ(*s.value("cars"), 0);
  EXPECT_DOUBLE_EQ(*s.value("found"), 0);
  for (const auto& k : metric_keys())
    if (k != "cars" && k != "found") {
      EXPECT_FALSE(s.value(k).has_value()) << k;
    }
  const data::Metrics m = to_metrics(s, {}, {});
  EXPECT_FALSE(m.get("objects.detection_ap50").has_value());
  EXPECT_EQ(*m.get("objects.cars"), 0.0);
  const json j = summary_json(s);
  EXPECT_EQ(j.size(), metric_keys().size());
  EXPECT_TRUE(j["detection_ap50"].is_null());
  // Cars but no detection at all: AP 0, nothing found.
  Street st;
  for (auto& dv : st.in.detections.views) dv.boxes.clear();
  const ObjectsScore miss = score_objects(st.in, {});
  EXPECT_DOUBLE_EQ(*miss.value("detection_ap50"), 0.0);
  EXPECT_DOUBLE_EQ(*miss.value("found"), 0.0);
  EXPECT_FALSE(miss.value("retrieval_top1").has_value());
}

TEST(ChainTime, SumsEachProducerOnce) {
  test::TempDir tmp;
  auto make = [&](const char* dir, json producer) {
    ArtifactWriter w(tmp / dir, DataType::Detections);
    w.write_text("x.txt", "x");
    if (!producer.is_null()) w.meta()["producer"] = producer;
    return w.finish();
  };
  const Artifact d = make("d", {{"node", "detect"}, {"type", "ibr.objects.detect"}, {"wall_s", 2.5}});
  const Artifact p = make("p", {{"node", "pose"}, {"type", "ibr.objects.pose"}, {"wall_s", 1.5}});
  const Artifact p2 = make("p2", {{"node", "pose"}, {"type", "ibr.objects.pose"}, {"wall_s", 1.5}});
  const Artifact none = make("n", nullptr);
  const ChainTime t = chain_time({&d, &p, &p2, &none});
  EXPECT_DOUBLE_EQ(*t.seconds, 4.0);
  EXPECT_EQ(t.nodes.size(), 2u);
  EXPECT_FALSE(chain_time({&none}).seconds.has_value());
  ObjectsScore s;
  s.values = {{"seconds", std::nullopt}};
  set_seconds(s, t);
  EXPECT_DOUBLE_EQ(*s.value("seconds"), 4.0);
}

// The branch's cost is every node the object nodes recorded, detector first,
// not only the producers of the linked inputs.
TEST(ChainTime, TheRecordedChainWinsOverProducerRecords) {
  json chain = data::chain_with(json::object(), "detect", "ibr.detect.cars", 6.0);
  chain = data::chain_with({{"chain", chain}}, "group", "ibr.detect.multiview", 0.25);
  chain = data::chain_with({{"chain", chain}}, "retrieve", "ibr.cad.retrieve", 1.5);
  ASSERT_EQ(chain.size(), 3u);
  const ChainTime t = chain_time({}, chain);
  ASSERT_TRUE(t.seconds.has_value());
  EXPECT_DOUBLE_EQ(*t.seconds, 7.75);
  EXPECT_EQ(std::get<0>(t.nodes.front()), "detect");
  EXPECT_FALSE(chain_time({}, json::array()).seconds.has_value());
}
