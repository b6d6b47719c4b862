// The viewer's camera maths: moves are in the camera frame, turns keep the
// centre and an orthonormal frame, snapping is exact.
#include "ibrflow/viewer/fly_camera.h"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>

using namespace ibrflow;
using ibrflow::viewer::FlyCamera;

namespace {

data::Camera camera_at(const Eigen::Vector3d& centre) {
  data::Camera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 50;
  c.cx = 32;
  c.cy = 24;
  c.R = Eigen::Matrix3d::Identity();
  c.t = -centre;
  return c;
}

}  // namespace

TEST(FlyCamera, ForwardMovesAlongTheViewingDirection) {
  FlyCamera f(camera_at({1, 2, 3}), 1.0);
  f.move({0, 0, 0.5});
  EXPECT_TRUE(f.camera().centre().isApprox(Eigen::Vector3d(1, 2, 3.5), 1e-12));
  f.turn(M_PI / 2, 0);  // now looking along +x
  f.move({0, 0, 1});
  EXPECT_NEAR(f.camera().centre().x(), 2.0, 1e-9);
  EXPECT_NEAR(f.camera().centre().z(), 3.5, 1e-9);
}

TEST(FlyCamera, TurnsKeepTheCentreAndAnOrthonormalFrame) {
  FlyCamera f(camera_at({0.5, -1, 2}), 1.0);
  for (int i = 0; i < 10000; ++i) f.turn(0.001, 0.0007);
  const Eigen::Matrix3d& R = f.camera().R;
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(f.camera().centre().isApprox(Eigen::Vector3d(0.5, -1, 2), 1e-9));
}

TEST(FlyCamera, NonFiniteInputIsIgnored) {
  FlyCamera f(camera_at({0, 0, 0}), std::nan(""));
  EXPECT_EQ(f.scale(), 1.0);
  f.move({std::nan(""), 0, 0});
  f.turn(INFINITY, 0);
  EXPECT_TRUE(f.camera().centre().allFinite());
  EXPECT_TRUE(f.camera().R.isApprox(Eigen::Matrix3d::Identity()));
}

TEST(FlyCamera, SnapAndNearestCamera) {
  const std::vector<data::Camera> cams = {camera_at({0, 0, 0}), camera_at({1, 0, 0}),
                                          camera_at({2, 0, 0})};
  FlyCamera f(cams[0], viewer::camera_spacing(cams));
  EXPECT_DOUBLE_EQ(f.scale(), 1.0);
  f.move({1.2, 0, 0});
  EXPECT_EQ(viewer::nearest_camera(cams, f.camera()), 1);
  f.snap(cams[2]);
  EXPECT_EQ(f.camera().t, cams[2].t);
  EXPECT_EQ(viewer::camera_spacing({cams[0]}), 1.0);
  EXPECT_EQ(viewer::camera_spacing({cams[0], cams[0]}), 1.0);  // coincident: floored
}
