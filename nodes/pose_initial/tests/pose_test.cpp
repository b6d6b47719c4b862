// The pose solver on boxes projected from a known pose.
#include "ibrflow/pose_initial/nodes.h"
#include "ibrflow/pose_initial/pose.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace ibrflow;
using namespace ibrflow::pose_initial;
using Eigen::Vector3d;

namespace {

std::vector<Vector3d> box_points(const Vector3d& d) {
  std::vector<Vector3d> p;
  for (double x : {-0.5, 0.5})
    for (double y : {-0.5, 0.5})
      for (double z : {0.0, 1.0}) p.push_back({x * d.x(), y * d.y(), z * d.z()});
  return p;
}

data::Scene street(int views) {
  data::Scene s;
  for (int i = 0; i < views; ++i) {
    data::Camera c;
    c.name = "v" + std::to_string(i);
    c.width = 640, c.height = 480, c.fx = c.fy = 450, c.cx = 320, c.cy = 240;
    c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // looking +y, z up
    c.t = -c.R * Vector3d(-4 + 2.0 * i, -3, 1.6);
    s.cameras.push_back(c);
  }
  return s;
}

std::vector<ViewBox> boxes_of(const data::Scene& s, const std::vector<Vector3d>& pts, const Eigen::Matrix4d& T) {
  std::vector<ViewBox> out;
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    ViewBox b;
    b.camera = static_cast<int>(i);
    b.box = projected_box(pts, T, s.cameras[i]);
    out.push_back(b);
  }
  return out;
}

}  // namespace

TEST(Pose, DefaultsAreTheParamsStruct) {
  test::Runtime rt;
  register_pose_initial_nodes(rt.registry());
  test::expect_struct_defaults(rt.registry(), "ibr.pose.initial", param_table());
}

TEST(Pose, NearestPointOfRaysAndItsDegenerateCases) {
  const Vector3d X(1, 2, 3);
  std::vector<Vector3d> o{{0, 0, 0}, {5, 0, 0}, {0, 7, -1}}, d;
  for (const auto& p : o) d.push_back((X - p).normalized());
  Vector3d got;
  ASSERT_TRUE(nearest_point(o, d, got));
  EXPECT_LT((got - X).norm(), 1e-9);
  EXPECT_FALSE(nearest_point({o[0]}, {d[0]}, got));
  EXPECT_FALSE(nearest_point({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {0, 0, 1}}, got));  // parallel
}

TEST(Pose, RecoversPositionHeadingAndScaleFromBoxes) {
  const Vector3d dims(4.5, 1.8, 1.45);
  const auto pts = box_points(dims);
  const data::Scene s = street(5);
  const Vector3d up = Vector3d::UnitZ();
  for (const bool free_scale : {true, false}) {
    const double s_true = free_scale ? 1.15 : 1.0;
    const Eigen::Matrix4d T = pose_matrix({0.5, 6.0, 0.0}, 25.0, s_true, up, Vector3d::UnitX(), Vector3d::UnitY());
    PoseOptions o;
    o.free_scale = free_scale;
    // Retrieval's heading 8 deg off.
    const PoseResult r = pose_object(pts, dims, 33.0, boxes_of(s, pts, T), s, up, o);
    ASSERT_TRUE(r.ok) << r.note;
    EXPECT_LT((r.t - Vector3d(0.5, 6.0, 0.0)).norm(), 0.02 * dims.x()) << r.t.transpose();
    EXPECT_NEAR(r.yaw_deg, 25.0, 2.0);
    EXPECT_NEAR(r.scale, s_true, 0.02);
    EXPECT_LT(r.residual, 0.01);
  }
}

TEST(Pose, BorderCutEdgesAreIgnoredAndOneViewStillGivesAPose) {
  const Vector3d dims(4.5, 1.8, 1.45);
  const auto pts = box_points(dims);
  const data::Scene s = street(3);
  const Vector3d truth(-8.0, 5.0, 0.0);
  const Eigen::Matrix4d T = pose_matrix(truth, 0.0, 1.0, Vector3d::UnitZ(), Vector3d::UnitX(), Vector3d::UnitY());
  // The car's rear leaves the images on the left: the detector's boxes stop
  // at the border, and those edges must not pull the model.
  std::vector<ViewBox> boxes;
  for (auto b : boxes_of(s, pts, T)) {
    const data::Box whole = b.box;
    b.box = data::clip(whole, 640, 480);
    if (b.box.empty()) continue;
    b.cut[0] = whole.x0 < 0;
    boxes.push_back(b);
  }
  ASSERT_GE(boxes.size(), 2u);
  ASSERT_TRUE(boxes[0].cut[0]);
  PoseOptions o;
  o.free_scale = false;
  const PoseResult r = pose_object(pts, dims, 0.0, boxes, s, Vector3d::UnitZ(), o);
  ASSERT_TRUE(r.ok);
  EXPECT_GE(r.edges_ignored, 1);
  EXPECT_LT((r.t - truth).norm(), 0.05 * dims.x()) << r.t.transpose();
  const PoseResult one = pose_object(pts, dims, 0.0, {boxes[0]}, s, Vector3d::UnitZ(), o);
  ASSERT_TRUE(one.ok) << one.note;
  EXPECT_LT((one.t - truth).norm(), 0.15 * dims.x()) << one.t.transpose();
  EXPECT_FALSE(pose_object(pts, dims, 0.0, {}, s, Vector3d::UnitZ(), o).ok);
  EXPECT_FALSE(pose_object({}, dims, 0.0, boxes, s, Vector3d::UnitZ(), o).ok);
}

// Grouping can join a box of the next car, cut by the border, to an
// object: the whole boxes' pose decides which cut boxes join the fit.
TEST(Pose, ACutBoxOfAnotherCarIsDroppedByTheWholeBoxes) {
  const Vector3d dims(4.5, 1.8, 1.45);
  const auto pts = box_points(dims);
  const data::Scene s = street(5);
  const Vector3d up = Vector3d::UnitZ(), truth(0.5, 6.0, 0.0);
  const Eigen::Matrix4d T = pose_matrix(truth, 0.0, 1.0, up, Vector3d::UnitX(), Vector3d::UnitY());
  std::vector<ViewBox> boxes = boxes_of(s, pts, T);
  // Another car, nearer than this one and 9.5 m to its left, larger, cut by
  // the left border of view 0.
  const Eigen::Matrix4d other = pose_matrix({-9.0, 4.0, 0.0}, 0.0, 1.4, up, Vector3d::UnitX(), Vector3d::UnitY());
  ViewBox wrong;
  wrong.camera = 0;
  const data::Box whole = projected_box(pts, other, s.cameras[0]);
  wrong.box = data::clip(whole, 640, 480);
  wrong.cut[0] = whole.x0 < 0;
  ASSERT_TRUE(wrong.cut[0] && !wrong.box.empty());
  boxes.push_back(wrong);
  PoseOptions o;
  o.free_scale = false;
  const PoseResult r = pose_object(pts, dims, 0.0, boxes, s, up, o);
  ASSERT_TRUE(r.ok) << r.note;
  EXPECT_NE(r.note.find("1 cut box"), std::string::npos) << r.note;
  EXPECT_LT((r.t - truth).norm(), 0.02 * dims.x()) << r.t.transpose();
  // Taken in, the same box moves the car.
  o.cut_box_tolerance = 1e3;
  o.cut_box_iou = 0;
  const PoseResult all = pose_object(pts, dims, 0.0, boxes, s, up, o);
  ASSERT_TRUE(all.ok);
  EXPECT_GT((all.t - truth).norm(), (r.t - truth).norm());
}

// Ground contact: boxes cut at the bottom leave the car's height free
// (scale and distance trade off); the points of the floor under it pin it.
TEST(Pose, GroundPointsStandTheModelOnTheFloor) {
  const Vector3d dims(4.5, 1.8, 1.45);
  const auto pts = box_points(dims);
  data::Scene s = street(5);
  for (double x = -6; x <= 6; x += 0.25)
    for (double y = 2; y <= 10; y += 0.5) {
      data::ScenePoint p;
      p.X = {x, y, 0.3};  // a raised pavement
      s.points.push_back(p);
    }
  const Vector3d truth(0.5, 6.0, 0.3);
  const Eigen::Matrix4d T = pose_matrix(truth, 0.0, 1.0, Vector3d::UnitZ(), Vector3d::UnitX(), Vector3d::UnitY());
  // One view, and a wall hides the wheels: no bottom edge, so size and
  // distance trade off along the view's rays.
  std::vector<ViewBox> boxes{boxes_of(s, pts, T)[2]};
  boxes[0].box.y1 -= 12;
  boxes[0].cut[3] = true;
  PoseOptions o;
  o.ground = true;
  const PoseResult r = pose_object(pts, dims, 0.0, boxes, s, Vector3d::UnitZ(), o);
  ASSERT_TRUE(r.ok) << r.note;
  ASSERT_TRUE(r.ground.has_value());
  EXPECT_NEAR(*r.ground, 0.3, 1e-9);
  EXPECT_NEAR(r.t.z(), 0.3, 0.01);
  EXPECT_LT((r.t - truth).norm(), 0.05 * dims.x()) << r.t.transpose();
  PoseOptions floating = o;
  floating.ground = false;
  const PoseResult f = pose_object(pts, dims, 0.0, boxes, s, Vector3d::UnitZ(), floating);
  std::cout << "without the ground: base at z " << f.t.z() << ", scale " << f.scale << '\n';
  EXPECT_GT(std::abs(f.t.z() - 0.3), 0.02) << "the case does not need the ground";
  // Without points it still poses, and says why the ground was not used.
  data::Scene bare = s;
  bare.points.clear();
  const PoseResult b = pose_object(pts, dims, 0.0, boxes, bare, Vector3d::UnitZ(), o);
  EXPECT_TRUE(b.ok);
  EXPECT_FALSE(b.ground.has_value());
  EXPECT_NE(b.note.find("ground"), std::string::npos);
}
