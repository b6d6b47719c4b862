// The cars' scoring on a constructed case with a known answer: a box "car"
// whose truth mask is its own silhouette; aligned onto the truth it scores
// IoU 1 and no error, its initial pose off by a known shift scores less.
#include "ibrflow/eval_cars/score.h"
#include "ibrflow/pose_align/raster.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::eval_cars;

namespace {

data::TriMesh box_car() {  // 4 x 2 x 1.5, origin at the ground contact's centre
  data::TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? 2.0 : -2.0, i & 2 ? 1.0 : -1.0, i & 4 ? 1.5 : 0.0});
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

// 10 m in front of the car, looking along +Y, image y down = world -Z.
data::Camera camera() {
  data::Camera c;
  c.name = "v0";
  c.width = 320, c.height = 240;
  c.fx = c.fy = 300, c.cx = 160, c.cy = 120;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  c.t = -c.R * Eigen::Vector3d(0, -10, 0.75);
  return c;
}

Eigen::Matrix4d shifted(double dx) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = dx;
  return T;
}

struct Case {
  data::TriMesh mesh = box_car();
  CarsInputs in;
};

Case make_case(double initial_shift, bool through_align = true) {
  Case k;
  const data::Camera c = camera();
  std::vector<Eigen::Vector3d> v = k.mesh.vertices;
  const pose_align::Raster r = pose_align::rasterize(v, k.mesh.faces, c);
  cv::Mat inst;
  r.mask.convertTo(inst, CV_16U, 1.0 / 255);  // id 1
  k.in.instance["v0"] = inst;
  k.in.cameras["v0"] = c;
  data::TruthObject t;
  t.id = 1, t.name = "box", t.dimensions = {4, 2, 1.5};
  k.in.truth.objects.push_back(t);
  const data::Box b{double(r.box.x), double(r.box.y), double(r.box.x + r.box.width), double(r.box.y + r.box.height)};
  k.in.truth.views["v0"] = {{1, b, b, cv::countNonZero(r.mask), false}};
  data::Detection d;
  d.box = b, d.score = 0.9, d.object = 0;
  k.in.detections.views.push_back({"v0", c.width, c.height, {d}});
  data::ObjectPose p;
  p.object = 0, p.posed = true, p.model = 0, p.name = "box";
  p.model_to_world = Eigen::Matrix4d::Identity();
  if (through_align)
    p.extra["align"] = {{"ok", true}, {"initial_model_to_world", data::matrix_to_json(shifted(initial_shift))}};
  k.in.poses.objects.push_back(p);
  k.in.align_seconds = 3.0;
  return k;
}

}  // namespace

TEST(Cars, AnAlignedCarScoresItsTrueSilhouetteAndItsInitialPoseLess) {
  Case k = make_case(0.4);
  k.in.mesh = [&](int m) { return m == 0 ? &k.mesh : nullptr; };
  const CarsScore s = score_cars(k.in, EvalCarsOptions{});
  ASSERT_EQ(s.cars.size(), 1u);
  EXPECT_NEAR(*s.value("iou_aligned"), 1.0, 1e-9);
  // A 4 m car moved 0.4 m sideways overlaps by about 3.6 / 4.4 of its width.
  EXPECT_NEAR(*s.value("iou_initial"), 3.6 / 4.4, 0.03);
  EXPECT_NEAR(*s.value("translation_error_pct_initial_median"), 10.0, 1e-9);
  EXPECT_NEAR(*s.value("translation_error_pct_aligned_median"), 0.0, 1e-9);
  EXPECT_NEAR(*s.value("rotation_error_deg_aligned_median"), 0.0, 1e-6);
  EXPECT_EQ(*s.value("aligned"), 1.0);
  EXPECT_DOUBLE_EQ(*s.value("seconds_per_car"), 3.0);
  const data::Metrics m = to_metrics(s);
  EXPECT_NE(m.find_table("cars_per_car"), nullptr);
}

TEST(Cars, PosesThatSkippedTheAlignmentScoreTheSameTwiceWithANote) {
  Case k = make_case(0.0, false);
  k.in.mesh = [&](int m) { return m == 0 ? &k.mesh : nullptr; };
  const CarsScore s = score_cars(k.in, EvalCarsOptions{});
  EXPECT_EQ(*s.value("iou_initial"), *s.value("iou_aligned"));
  EXPECT_FALSE(s.value("seconds_per_car").has_value());
  ASSERT_FALSE(s.notes.empty());
  EXPECT_NE(s.notes.front().find("ibr.pose.align"), std::string::npos);
}

TEST(Cars, NoMeshOrNoPoseLeavesTheFiguresUndefined) {
  Case k = make_case(0.4);
  k.in.mesh = [](int) -> const data::TriMesh* { return nullptr; };
  CarsScore s = score_cars(k.in, EvalCarsOptions{});
  EXPECT_FALSE(s.value("iou_aligned").has_value());
  EXPECT_TRUE(s.value("translation_error_pct_aligned_median").has_value());
  k.in.poses.objects.clear();
  s = score_cars(k.in, EvalCarsOptions{});
  EXPECT_TRUE(s.cars.empty());
  EXPECT_FALSE(s.value("iou_initial").has_value());
  ASSERT_FALSE(s.notes.empty());
}
