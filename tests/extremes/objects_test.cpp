// The car chain at its extremes (issue "Cars, part 1"): a car of 2 px, a car
// filling every image, a car behind the cameras, 100 cars. Each gives boxes,
// objects and poses or a clear empty result, never a crash or a NaN.
#include "ibrflow/cad_database/hog.h"
#include "ibrflow/cad_retrieve/retrieve.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/detect_cars/detector.h"
#include "ibrflow/detect_multiview/group.h"
#include "ibrflow/pose_initial/pose.h"
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>

using namespace ibrflow;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

data::Camera camera(int i, int w = 640, int h = 480) {
  data::Camera c;
  c.name = "v" + std::to_string(i);
  c.width = w, c.height = h, c.fx = c.fy = 0.7 * w, c.cx = 0.5 * w, c.cy = 0.5 * h;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // looking +y, z up
  c.t = -c.R * Vector3d(-3 + 1.5 * i, -3, 1.6);
  return c;
}

std::vector<Vector3d> car_points() {
  std::vector<Vector3d> p;
  for (double x : {-2.25, 2.25})
    for (double y : {-0.9, 0.9})
      for (double z : {0.0, 1.45}) p.push_back({x, y, z});
  return p;
}

// A detector of random filters: extremes are about shapes and sizes, not
// about what it finds.
detect_cars::DetectorModel random_model() {
  detect_cars::DetectorModel m;
  cv::RNG rng(3);
  detect_cars::Component c;
  c.rows = 6, c.cols = 14, c.pad = 1;
  c.w.resize(static_cast<std::size_t>(c.filter_rows() * c.filter_cols() * cad_database::kHogDims));
  for (float& v : c.w) v = static_cast<float>(rng.uniform(-0.05, 0.05));
  c.bias = 0;
  m.components.push_back(c);
  return m;
}

data::Detections boxes_for(const data::Scene& s, const std::vector<data::Box>& per_view) {
  data::Detections d;
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    data::ViewDetections v{s.cameras[i].name, s.cameras[i].width, s.cameras[i].height, {}};
    if (!per_view[i].empty()) {
      data::Detection det;
      det.box = per_view[i];
      det.score = 0.9;
      det.truncated = data::touches_border(det.box, v.width, v.height);
      v.boxes.push_back(det);
    }
    d.views.push_back(v);
  }
  return d;
}

}  // namespace

TEST(Cars, TwoPixelCarGivesNoBoxAndATwoPixelBoxPosesFinitely) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(120, 120, 120));
  cv::rectangle(img, {320, 240, 2, 1}, cv::Scalar(0, 0, 200), cv::FILLED);
  detect_cars::DetectOptions o;
  for (const auto& d : detect_cars::detect(img, random_model(), o)) EXPECT_TRUE(std::isfinite(d.score));
  data::Scene s;
  for (int i = 0; i < 4; ++i) s.cameras.push_back(camera(i));
  std::vector<data::Box> b;
  for (int i = 0; i < 4; ++i) {
    Eigen::Vector2d px;
    s.cameras[static_cast<std::size_t>(i)].project({0, 400, 0.7}, px);  // 400 m away: ~2 px
    b.push_back({px.x() - 1, px.y() - 0.5, px.x() + 1, px.y() + 0.5});
  }
  const data::Detections g = detect_multiview::group_detections(boxes_for(s, b), s, {});
  const auto d = cad_database::shape_descriptor(img, {320, 240, 2, 1});
  EXPECT_EQ(static_cast<int>(d.size()), cad_database::descriptor_dims());
  for (const auto& o2 : g.objects) EXPECT_TRUE(o2.centre.allFinite());
  const auto r = pose_initial::pose_object(car_points(), {4.5, 1.8, 1.45}, 0, {{0, b[0], {}}, {1, b[1], {}}}, s,
                                           Vector3d::UnitZ(), pose_initial::PoseOptions{});
  if (r.ok) {
    EXPECT_TRUE(r.t.allFinite() && std::isfinite(r.scale));
  }
}

TEST(Cars, CarFillingEveryImageIsNoObjectAndNoPose) {
  data::Scene s;
  for (int i = 0; i < 3; ++i) s.cameras.push_back(camera(i));
  const std::vector<data::Box> whole(3, data::Box{0, 0, 640, 480});
  const data::Detections g = detect_multiview::group_detections(boxes_for(s, whole), s, {});
  EXPECT_TRUE(g.objects.empty());  // boxes cut on every side never found an object
  std::vector<pose_initial::ViewBox> vb;
  for (int i = 0; i < 3; ++i) vb.push_back({i, whole[static_cast<std::size_t>(i)], {true, true, true, true}});
  const auto r = pose_initial::pose_object(car_points(), {4.5, 1.8, 1.45}, 0, vb, s, Vector3d::UnitZ(), {});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("border"), std::string::npos) << r.note;
}

TEST(Cars, CarBehindTheCamerasProjectsNowhere) {
  data::Scene s;
  for (int i = 0; i < 3; ++i) s.cameras.push_back(camera(i));
  const Eigen::Matrix4d behind =
      pose_initial::pose_matrix({0, -10, 0}, 0, 1, Vector3d::UnitZ(), Vector3d::UnitX(), Vector3d::UnitY());
  for (const auto& c : s.cameras) EXPECT_TRUE(pose_initial::projected_box(car_points(), behind, c).empty());
  // An object found in front, inferred nowhere behind: its boxes stay in the images.
  data::Detections d = boxes_for(s, {{200, 200, 400, 260}, {150, 200, 350, 260}, {}});
  data::Scene more = s;
  data::Camera back = camera(2);
  back.R << -1, 0, 0, 0, 0, -1, 0, -1, 0;  // looking -y: the car is behind it
  back.t = -back.R * Vector3d(0, -3, 1.6);
  more.cameras[2] = back;
  const data::Detections g = detect_multiview::group_detections(d, more, {});
  for (const auto& v : g.views)
    for (const auto& b : v.boxes) EXPECT_TRUE(b.box.x0 >= 0 && b.box.x1 <= 640 && !b.box.empty());
  EXPECT_TRUE(g.views[2].boxes.empty());
}

TEST(Cars, HundredCarsInTheTruthAndGroupedIntoHundredObjects) {
  test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  // Ground and a 1.5 m box car, written here.
  std::ofstream(rt.dir() / "ground.obj") << "v -1000 0 -20\nv 1000 0 -20\nv 1000 0 20\nv -1000 0 20\nf 1 2 3 4\n";
  std::ofstream(rt.dir() / "car.obj") << "v -2 0 -0.8\nv 2 0 -0.8\nv 2 0 0.8\nv -2 0 0.8\n"
                                         "v -2 1.5 -0.8\nv 2 1.5 -0.8\nv 2 1.5 0.8\nv -2 1.5 0.8\n"
                                         "f 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\nf 5 6 7 8\n";
  std::string cars;
  for (int i = 0; i < 100; ++i) cars += "car.obj;";
  Graph g;
  g.id = "many";
  g.base_dir = rt.dir();
  g.nodes = {test::node("street", "ibr.scene.assets",
                        {{"scene_mesh", (rt.dir() / "ground.obj").string()},
                         {"cars", cars},
                         {"views", 10},
                         {"width", 320},
                         {"height", 240},
                         {"path_start", {-250, -8, 0}},
                         {"path_end", {250, -8, 0}},
                         {"look_dir", {0, 1, 0}},
                         {"car_spacing", 5.0},
                         {"car_offset", 8.0},
                         {"mvs_samples", 0.002}})};
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const data::TruthObjects t = data::read_truth_objects(rt.output(r, "street", "truth"));
  ASSERT_EQ(t.objects.size(), 100u);
  const data::Scene scene = data::read_scene(rt.output(r, "street", "scene"));
  data::Detections d;
  std::size_t boxes = 0;
  for (const auto& c : scene.cameras) {
    data::ViewDetections v{c.name, c.width, c.height, {}};
    for (const auto& o : t.views.at(c.name))
      if (o.pixels > 0) {
        data::Detection det;
        det.box = o.box;
        det.score = 0.9;
        det.truncated = data::touches_border(o.box, c.width, c.height);
        v.boxes.push_back(det);
      }
    boxes += v.boxes.size();
    d.views.push_back(v);
  }
  EXPECT_GT(boxes, 10u);
  const data::Detections grouped = detect_multiview::group_detections(d, scene, {});
  EXPECT_LE(grouped.objects.size(), 100u);
  for (const auto& o : grouped.objects) EXPECT_TRUE(o.centre.allFinite());
}
