// The mixed renderer's CPU pieces: which source superpixels a car drops,
// which mesh stands in for each object, and the composite.
#include "ibrflow/render_mixed/mixed.h"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace ibrflow;
using namespace ibrflow::render_mixed;

namespace {

data::TriMesh unit_cube() {
  data::TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 1.0 : 0.0);
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

// A camera 5 m in front of the origin looking along +y (world z up).
data::Camera camera_facing_origin() {
  data::Camera c;
  c.name = "c";
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 60;
  c.cx = 32;
  c.cy = 24;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // camera x = world x, camera y = -world z, camera z = world y
  c.t = -c.R * Eigen::Vector3d(0, -5, 0.5);
  return c;
}

data::ObjectPose posed(int object, int model, const Eigen::Vector3d& at) {
  data::ObjectPose p;
  p.object = object;
  p.model = model;
  p.posed = true;
  p.name = "cube";
  p.model_to_world.block<3, 1>(0, 3) = at;
  return p;
}

}  // namespace

TEST(DropCovered, OnlySuperpixelsMostlyUnderTheCarAreDropped) {
  // Superpixel 0 is the left half (all under the mask), 1 the right half
  // (a quarter of it under the mask), 2 has no pixel.
  cv::Mat ids(4, 8, CV_32S, cv::Scalar(0));
  ids(cv::Rect(4, 0, 4, 4)) = 1;
  cv::Mat mask(4, 8, CV_8U, cv::Scalar(0));
  mask(cv::Rect(0, 0, 5, 4)) = 255;
  std::vector<data::SuperpixelLabel> labels(3);
  for (auto& l : labels) l.label = 1;
  EXPECT_EQ(drop_covered(labels, ids, mask, 0.3), 1);
  EXPECT_EQ(labels[0].label, data::kLabelNone);
  EXPECT_EQ(labels[1].label, 1);
  EXPECT_EQ(labels[2].label, 1) << "a superpixel without pixels is never dropped";
  EXPECT_EQ(drop_covered(labels, ids, mask, 0.0), 1) << "cover 0 drops every touched superpixel; 0 was already none";
  EXPECT_EQ(labels[1].label, data::kLabelNone);
  EXPECT_EQ(labels[2].label, 1);
}

TEST(DropCovered, IdsBeyondTheLabelsAreIgnoredAndSizesMustAgree) {
  cv::Mat ids(2, 2, CV_32S, cv::Scalar(7));
  ids.at<int>(0, 0) = -1;
  std::vector<data::SuperpixelLabel> labels(2);
  EXPECT_EQ(drop_covered(labels, ids, cv::Mat(2, 2, CV_8U, cv::Scalar(255)), 0.5), 0);
  EXPECT_THROW(drop_covered(labels, ids, cv::Mat(3, 2, CV_8U, cv::Scalar(255)), 0.5), std::invalid_argument);
  EXPECT_THROW(drop_covered(labels, cv::Mat(2, 2, CV_8U), cv::Mat(2, 2, CV_8U), 0.5), std::invalid_argument);
}

TEST(PosedCars, TheChosenMeshPerObjectAndTheMorphFallsBackToTheAlignedModel) {
  const data::TriMesh cube = unit_cube();
  data::TriMesh morph = cube;
  for (auto& v : morph.vertices) v += Eigen::Vector3d(100, 0, 0);
  data::ObjectPoses poses;
  poses.objects.push_back(posed(1, 0, {1, 2, 0}));
  poses.objects.push_back(posed(2, 0, {-3, 0, 0}));
  poses.objects[1].extra["align"]["initial_model_to_world"] = data::matrix_to_json(Eigen::Matrix4d::Identity());
  data::ObjectPose unposed = posed(3, 0, {0, 0, 0});
  unposed.posed = false;
  poses.objects.push_back(unposed);
  poses.objects.push_back(posed(4, 9, {0, 0, 0}));  // a model without a mesh
  const auto db = [&](int model) -> const data::TriMesh* { return model == 0 ? &cube : nullptr; };
  const auto morphed = [&](int object) -> const data::TriMesh* { return object == 1 ? &morph : nullptr; };

  const auto m = posed_cars(poses, CarMesh::Morphed, db, morphed);
  ASSERT_EQ(m.size(), 2U) << "unposed objects and models without a mesh are left out";
  EXPECT_FALSE(m[0].fallback);
  EXPECT_NEAR(m[0].mesh.vertices[0].x(), 99.5, 1e-12) << "object 1: its morphed mesh as it is (world frame)";
  EXPECT_TRUE(m[1].fallback);
  EXPECT_NEAR(m[1].mesh.vertices[0].x(), -3.5, 1e-12) << "object 2: the database model at its pose";

  const auto a = posed_cars(poses, CarMesh::Aligned, db, morphed);
  ASSERT_EQ(a.size(), 2U);
  EXPECT_NEAR(a[0].mesh.vertices[0].y(), 1.5, 1e-12);
  const auto i = posed_cars(poses, CarMesh::Initial, db, morphed);
  ASSERT_EQ(i.size(), 2U);
  EXPECT_NEAR(i[0].mesh.vertices[0].y(), 1.5, 1e-12) << "no initial pose recorded: the pose is the initial one";
  EXPECT_NEAR(i[1].mesh.vertices[0].x(), -0.5, 1e-12) << "extra.align.initial_model_to_world";

  poses.objects[0].model_to_world(0, 0) = std::nan("");
  EXPECT_THROW(posed_cars(poses, CarMesh::Aligned, db, morphed), std::invalid_argument);
  poses.objects[0].model_to_world.setZero();
  EXPECT_THROW(posed_cars(poses, CarMesh::Aligned, db, morphed), std::invalid_argument);
}

TEST(Merged, FacesOfLaterCarsIndexTheirOwnVertices) {
  std::vector<PosedCar> cars(2);
  cars[0].mesh = cars[1].mesh = unit_cube();
  const data::TriMesh all = merged(cars);
  ASSERT_EQ(all.vertices.size(), 16U);
  ASSERT_EQ(all.faces.size(), 24U);
  EXPECT_EQ(all.faces[12], cars[1].mesh.faces[0] + Eigen::Vector3i::Constant(8));
  EXPECT_TRUE(merged({}).faces.empty());
}

TEST(CarMask, TheProjectedCarGrowsByTheMargin) {
  std::vector<PosedCar> cars(1);
  cars[0].mesh = unit_cube();
  const data::Camera c = camera_facing_origin();
  const cv::Mat m0 = car_mask(cars, c, 0), m3 = car_mask(cars, c, 3);
  ASSERT_EQ(m0.size(), cv::Size(64, 48));
  // A 1 m cube 4.5 m to 5.5 m away at f = 60 px: about 12 px wide.
  const int n0 = cv::countNonZero(m0);
  EXPECT_GT(n0, 100);
  EXPECT_LT(n0, 250);
  EXPECT_EQ(m0.at<std::uint8_t>(24, 32), 255) << "the cube's centre is at the principal point";
  EXPECT_EQ(m0.at<std::uint8_t>(2, 2), 0);
  EXPECT_GT(cv::countNonZero(m3), n0 + 4 * 3 * 10);
  EXPECT_EQ(cv::countNonZero(car_mask({}, c, 3)), 0);
}

TEST(Composite, TheCarCoversTheBackgroundWhereItIsSeen) {
  cv::Mat bg(2, 2, CV_8UC3, cv::Scalar(10, 10, 10)), cov(2, 2, CV_8U, cv::Scalar(0));
  cov.at<std::uint8_t>(0, 0) = 255;
  cv::Mat car(2, 2, CV_8UC3, cv::Scalar(200, 100, 50)), car_cov(2, 2, CV_8U, cv::Scalar(0));
  car_cov.at<std::uint8_t>(1, 1) = 255;
  composite(bg, cov, car, car_cov);
  EXPECT_EQ(bg.at<cv::Vec3b>(1, 1), cv::Vec3b(200, 100, 50));
  EXPECT_EQ(bg.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 10, 10));
  EXPECT_EQ(cv::countNonZero(cov), 2);
  EXPECT_THROW(composite(bg, cov, cv::Mat(3, 2, CV_8UC3), car_cov), std::invalid_argument);
}

TEST(CarMask, CarsBehindTheCameraOrDegenerateMeshesCoverNothing) {
  const data::Camera c = camera_facing_origin();
  std::vector<PosedCar> cars(2);
  cars[0].mesh = unit_cube();
  for (auto& v : cars[0].mesh.vertices) v += Eigen::Vector3d(0, -10, 0);  // 5 m behind the camera
  cars[1].mesh = unit_cube();
  for (auto& v : cars[1].mesh.vertices) v = Eigen::Vector3d(0, 0, 0.5);  // every vertex at one point
  EXPECT_LE(cv::countNonZero(car_mask(cars, c, 0)), 1);
  std::vector<data::SuperpixelLabel> labels(1);
  labels[0].label = 0;
  EXPECT_EQ(drop_covered(labels, cv::Mat(48, 64, CV_32S, cv::Scalar(0)), car_mask(cars, c, 0), 0.3), 0);
}
