// Retrieval with known answers: the database's own renders, seen by
// cameras around a model at a known heading, retrieve that model and
// heading; bearings and the ground basis.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow/cad_retrieve/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::cad_retrieve;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

// The database of the first `n` procedural shapes, small renders.
cad_database::Database database(test::Runtime& rt, int n) {
  register_cad_database_nodes(rt.registry());
  const auto shapes = cad_database::procedural_car_shapes();
  for (int i = 0; i < n; ++i)
    cad_database::write_procedural_car(rt.dir() / "cars", shapes[static_cast<std::size_t>(i)]);
  Graph g;
  g.id = "db";
  g.base_dir = rt.dir();
  g.nodes.push_back(test::node("db", "ibr.cad.database", {{"models", (rt.dir() / "cars").string()}, {"size", 96}}));
  const RunResult r = rt.run(g);
  if (!r.ok()) throw std::runtime_error(r.nodes[0].error);
  return cad_database::read_database(rt.output(r, "db", "database"));
}

}  // namespace

TEST(Retrieve, DefaultsAreTheParamsStruct) {
  test::Runtime rt;
  register_cad_retrieve_nodes(rt.registry());
  test::expect_struct_defaults(rt.registry(), "ibr.cad.retrieve", param_table());
}

TEST(Retrieve, BearingsAroundAnObjectInAZUpScene) {
  Eigen::Vector3d e1, e2;
  ground_basis(Eigen::Vector3d::UnitZ(), e1, e2);
  EXPECT_TRUE(e1.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(e2.isApprox(Eigen::Vector3d::UnitY()));
  data::Camera c;
  c.R = Eigen::Matrix3d::Identity();
  c.t = -Eigen::Vector3d(0, 5, 5);  // centre (0, 5, 5)
  const Bearing b = bearing(c, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(b.azimuth_deg, 90, 1e-9);
  EXPECT_NEAR(b.elevation_deg, 45, 1e-9);
  // Any up gives a right-handed basis.
  const Eigen::Vector3d up = Eigen::Vector3d(0.3, -0.9, 0.2).normalized();
  ground_basis(up, e1, e2);
  EXPECT_NEAR(e1.dot(up), 0, 1e-12);
  EXPECT_TRUE(e1.cross(e2).isApprox(up));
}

// Cameras of the database's own viewpoints around model `m` turned by
// `yaw`: a scene whose images are those renders.
TEST(Retrieve, TheDatabasesOwnRendersRetrieveTheirModelAndHeading) {
  test::Runtime rt;
  const cad_database::Database db = database(rt, 4);
  for (const int m : {1, 3}) {
    for (const double yaw : {0.0, 40.0}) {
      data::Scene scene;
      std::vector<cv::Mat> images;
      data::Detections det;
      // Viewpoints at azimuths 20, 30, 40 (elevation 10) of the model frame,
      // seen in a world where the model is turned by yaw about Z.
      const double c = std::cos(yaw * kPi / 180), s = std::sin(yaw * kPi / 180);
      Eigen::Matrix3d Rz;
      Rz << c, -s, 0, s, c, 0, 0, 0, 1;
      for (const int v : {38, 39, 40}) {
        data::Camera cam = db.camera(m, v);
        cam.name = "view_" + std::to_string(v);
        // x_c = R x_m + t with x_m = Rz^T x_w.
        cam.R = cam.R * Rz.transpose();
        scene.cameras.push_back(cam);
        images.push_back(db.colour(m, v));
        const cv::Rect b = db.mask_box(m, v);
        data::ViewDetections vd{cam.name, cam.width, cam.height, {}};
        data::Detection d;
        d.box = {double(b.x), double(b.y), double(b.x + b.width), double(b.y + b.height)};
        d.score = 1;
        d.object = 0;
        vd.boxes.push_back(d);
        det.views.push_back(vd);
      }
      data::DetectedObject obj;
      obj.id = 0;
      obj.centre = {0, 0, 0.5 * db.models[static_cast<std::size_t>(m)].dimensions.z()};
      obj.views = {0, 1, 2};
      det.objects.push_back(obj);
      const data::ObjectPoses p = retrieve(det, scene, images, db, RetrieveOptions{});
      ASSERT_EQ(p.objects.size(), 1u);
      ASSERT_FALSE(p.objects[0].ranked.empty());
      EXPECT_EQ(p.objects[0].ranked[0].model, m) << "yaw " << yaw;
      const double got = p.objects[0].extra.at("yaw_deg").get<double>();
      const double err = std::abs(std::remainder(got - yaw, 360.0));
      EXPECT_LE(err, 5.0) << "model " << m << " yaw " << yaw << " got " << got;
      ASSERT_EQ(p.objects[0].views.size(), 3u);
      EXPECT_NEAR(p.objects[0].views[1].azimuth_deg, 30, 10.01);
    }
  }
}

TEST(Retrieve, ObjectsWithoutBoxesAndEmptyDatabasesAreClearNotCrashes) {
  test::Runtime rt;
  const cad_database::Database db = database(rt, 1);
  data::Detections det;
  data::DetectedObject lonely;
  lonely.id = 3;
  det.objects.push_back(lonely);
  const data::ObjectPoses p = retrieve(det, data::Scene{}, {}, db, RetrieveOptions{});
  ASSERT_EQ(p.objects.size(), 1u);
  EXPECT_TRUE(p.objects[0].ranked.empty());
  EXPECT_TRUE(retrieve(data::Detections{}, data::Scene{}, {}, db, RetrieveOptions{}).objects.empty());
  EXPECT_THROW(retrieve(det, data::Scene{}, {}, cad_database::Database{}, RetrieveOptions{}), std::invalid_argument);
  RetrieveOptions bad;
  bad.whiten = "zca";
  EXPECT_THROW(fit_whitening(db.descriptors, bad), std::invalid_argument);
}
