// Grouping boxes into objects on a constructed street: two cars seen by a
// row of cameras, one missed box, one spurious box.
#include "ibrflow/detect_multiview/group.h"
#include "ibrflow/detect_multiview/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::detect_multiview;
using Eigen::Vector3d;

namespace {

data::Camera camera(int i) {
  data::Camera c;
  c.name = "view_" + std::to_string(i);
  c.width = 640, c.height = 480;
  c.fx = c.fy = 500, c.cx = 320, c.cy = 240;
  // Looking along +y, x right, z up -> camera y down.
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Vector3d C(-3.0 + 1.2 * i, -2.0, 1.5);
  c.t = -c.R * C;
  return c;
}

struct Car {
  Vector3d centre;  // of its box
  Vector3d size{4.5, 1.8, 1.5};
};

data::Box project(const data::Camera& c, const Car& car) {
  data::Box b{1e9, 1e9, -1e9, -1e9};
  for (double dx : {-0.5, 0.5})
    for (double dy : {-0.5, 0.5})
      for (double dz : {-0.5, 0.5}) {
        Eigen::Vector2d p;
        c.project(car.centre + Vector3d(dx, dy, dz).cwiseProduct(car.size), p);
        b = {std::min(b.x0, p.x()), std::min(b.y0, p.y()), std::max(b.x1, p.x()), std::max(b.y1, p.y())};
      }
  return b;
}

// Points on each car's camera-facing side, seen by every view.
data::Scene street(const std::vector<Car>& cars, int views, bool points = true) {
  data::Scene s;
  for (int i = 0; i < views; ++i) s.cameras.push_back(camera(i));
  if (!points) return s;
  for (const Car& car : cars)
    for (double u = -0.45; u <= 0.45; u += 0.05)
      for (double w = -0.45; w <= 0.45; w += 0.1) {
        data::ScenePoint p;
        p.X = car.centre + Vector3d(u * car.size.x(), -0.5 * car.size.y(), w * car.size.z());
        for (int i = 0; i < views; ++i) p.track.push_back({i, Eigen::Vector2d::Zero()});
        s.points.push_back(p);
      }
  return s;
}

data::Detections boxes(const data::Scene& s, const std::vector<Car>& cars, int skip_view_of_first) {
  data::Detections d;
  for (int i = 0; i < static_cast<int>(s.cameras.size()); ++i) {
    data::ViewDetections v{s.cameras[static_cast<std::size_t>(i)].name, 640, 480, {}};
    for (std::size_t k = 0; k < cars.size(); ++k) {
      if (k == 0 && i == skip_view_of_first) continue;
      data::Detection det;
      det.box = project(s.cameras[static_cast<std::size_t>(i)], cars[k]);
      det.score = 0.9 - 0.1 * k;
      v.boxes.push_back(det);
    }
    d.views.push_back(v);
  }
  return d;
}

}  // namespace

TEST(Group, DefaultsAreTheParamsStruct) {
  test::Runtime rt;
  register_detect_multiview_nodes(rt.registry());
  test::expect_struct_defaults(rt.registry(), "ibr.detect.multiview", param_table());
}

TEST(Group, LiftedBoxLandsOnTheCarSide) {
  const std::vector<Car> cars{{{0.5, 6.0, 0.75}}};
  const data::Scene s = street(cars, 6);
  const Lifted l = lift_box(s, 2, project(s.cameras[2], cars[0]), GroupOptions{});
  ASSERT_TRUE(l.from_points);
  EXPECT_NEAR(l.centre.y(), 6.0 - 0.9, 0.2);  // the visible side
  EXPECT_NEAR(l.centre.x(), 0.5, 0.3);
}

TEST(Group, TwoCarsBecomeTwoObjectsAndTheMissedBoxIsInferred) {
  const std::vector<Car> cars{{{0.5, 6.0, 0.75}}, {{6.0, 6.5, 0.75}}};
  for (const bool with_points : {true, false}) {
    const data::Scene s = street(cars, 6, with_points);
    data::Detections d = boxes(s, cars, 3);
    // A spurious box in one view only.
    d.views[2].boxes.push_back({{500, 20, 560, 60}, 0.95, "car", false, 0, -1, false});
    const data::Detections g = group_detections(d, s, GroupOptions{});
    ASSERT_EQ(g.objects.size(), 2u) << "points " << with_points;
    for (const auto& o : g.objects) EXPECT_EQ(o.views.size(), 6u);
    // All boxes of car 0 share one object; the spurious one has none.
    const int id0 = g.views[0].boxes[0].object;
    for (int v : {0, 1, 2, 4, 5}) EXPECT_EQ(g.views[static_cast<std::size_t>(v)].boxes[0].object, id0);
    bool spurious_ungrouped = false;
    for (const auto& b : g.views[2].boxes) spurious_ungrouped |= b.box.x0 == 500 && b.object == -1;
    EXPECT_TRUE(spurious_ungrouped);
    const auto& v3 = g.views[3].boxes;
    const auto inferred = std::find_if(v3.begin(), v3.end(), [](const data::Detection& b) { return b.inferred; });
    ASSERT_NE(inferred, v3.end());
    EXPECT_EQ(inferred->object, id0);
    EXPECT_GT(data::iou(inferred->box, project(s.cameras[3], cars[0])), 0.6) << "points " << with_points;
    EXPECT_EQ(g.objects[static_cast<std::size_t>(id0)].detected_in, 5);
  }
}

// A box cut by the border whose centre ray passes the object and whose
// height fits it, but which reaches far past the object's extent: another
// car's, and it must not join.
TEST(Group, ACutBoxReachingPastTheObjectDoesNotJoinIt) {
  const std::vector<Car> cars{{{0.5, 6.0, 0.75}}};
  const data::Scene s = street(cars, 6, false);
  data::Detections d = boxes(s, cars, 5);
  const data::Box own = project(s.cameras[5], cars[0]);
  const double cx = 0.5 * (own.x0 + own.x1);
  data::Detection wrong;
  wrong.box = {0, own.y0, cx + 1.2 * (own.x1 - own.x0), own.y1};  // left-cut, as tall as the car
  wrong.score = 0.8;
  wrong.truncated = true;
  d.views[5].boxes.push_back(wrong);
  // The same box, cut where the object ends, joins.
  data::Detections fits = d;
  fits.views[5].boxes.back().box.x1 = own.x1;
  const data::Detections g = group_detections(d, s, GroupOptions{}), h = group_detections(fits, s, GroupOptions{});
  ASSERT_EQ(g.objects.size(), 1u);
  ASSERT_EQ(h.objects.size(), 1u);
  const auto real = [](const data::ViewDetections& v) {
    return std::find_if(v.boxes.begin(), v.boxes.end(), [](const data::Detection& b) { return !b.inferred; });
  };
  EXPECT_EQ(real(g.views[5])->object, -1);
  EXPECT_EQ(real(h.views[5])->object, 0);
}

TEST(Group, OneViewNoCameraAndNoBoxesGiveNoObjectsNotACrash) {
  const std::vector<Car> cars{{{0.5, 6.0, 0.75}}};
  const data::Scene s = street(cars, 1);
  const data::Detections one = group_detections(boxes(s, cars, -1), s, GroupOptions{});
  EXPECT_TRUE(one.objects.empty());
  EXPECT_EQ(one.views[0].boxes.size(), 1u);
  data::Detections strangers = boxes(street(cars, 3), cars, -1);
  for (auto& v : strangers.views) v.view += "_elsewhere";
  EXPECT_TRUE(group_detections(strangers, street(cars, 3), GroupOptions{}).objects.empty());
  EXPECT_TRUE(group_detections(data::Detections{}, s, GroupOptions{}).objects.empty());
}
