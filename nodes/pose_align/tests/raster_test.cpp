// The CPU silhouettes the alignment matches: a cube's mask, depth and
// outward normals have known values; a car at the image border gives no
// silhouette points on the border; the colour energy prefers the true
// boundary.
#include "ibrflow/pose_align/raster.h"
#include "ibrflow/pose_align/match.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace ibrflow;
using namespace ibrflow::pose_align;

namespace {

data::TriMesh cube(double h) {
  data::TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h});
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

// Looking down +Z from z = -5 (the cube's front face at z = -1: depth 4).
data::Camera camera(int w = 200, int h = 160) {
  data::Camera c;
  c.width = w, c.height = h;
  c.fx = c.fy = 200;
  c.cx = w / 2.0, c.cy = h / 2.0;
  c.t = {0, 0, 5};
  return c;
}

}  // namespace

TEST(Raster, ACubeHasItsProjectedSquareAndFrontDepth) {
  const auto m = cube(1);
  const Raster r = rasterize(m.vertices, m.faces, camera());
  // The front face spans +-1 at depth 4: +-50 px around the centre.
  EXPECT_NEAR(r.box.width, 100, 1);
  EXPECT_NEAR(r.box.height, 100, 1);
  EXPECT_NEAR(cv::countNonZero(r.mask), 100 * 100, 250);
  EXPECT_NEAR(r.depth.at<float>(80, 100), 4.0, 1e-4);
  EXPECT_EQ(r.depth.at<float>(5, 5), 0.0f);
  EXPECT_GE(r.face.at<int>(80, 100), 0);
  EXPECT_DOUBLE_EQ(mask_iou(r.mask, r.mask), 1.0);
}

TEST(Raster, SilhouetteNormalsPointOutOfTheMaskAndItsPointsLieOnTheSurface) {
  const auto m = cube(1);
  const data::Camera c = camera();
  const auto pts = silhouette(rasterize(m.vertices, m.faces, c), c, 1);
  ASSERT_GT(pts.size(), 300u);
  for (const auto& p : pts) {
    const Eigen::Vector2d out = p.px - Eigen::Vector2d(100, 80);
    // Away from the corners the normal is the side's axis.
    if (std::abs(std::abs(out.x()) - std::abs(out.y())) > 10) {
      const Eigen::Vector2d axis = std::abs(out.x()) > std::abs(out.y()) ? Eigen::Vector2d(out.x() > 0 ? 1 : -1, 0)
                                                                         : Eigen::Vector2d(0, out.y() > 0 ? 1 : -1);
      EXPECT_GT(p.normal.dot(axis), 0.95) << p.px.transpose();
    }
    EXPECT_NEAR(p.X.z(), -1.0, 1e-3);  // on the front face
    EXPECT_LE(p.X.head<2>().cwiseAbs().maxCoeff(), 1.0 + 1e-2);
  }
}

TEST(Raster, ACarCutByTheBorderHasNoSilhouetteThere) {
  auto m = cube(1);
  for (auto& v : m.vertices) v.x() += 1.8;  // past the right border
  const data::Camera c = camera();
  const Raster r = rasterize(m.vertices, m.faces, c);
  EXPECT_EQ(r.box.x + r.box.width, c.width);
  for (const auto& p : silhouette(r, c, 1)) EXPECT_LT(p.px.x(), c.width - 1.0);
}

TEST(Raster, TrianglesBehindTheCameraAreSkipped) {
  auto m = cube(1);
  for (auto& v : m.vertices) v.z() -= 10;  // behind the camera
  const Raster r = rasterize(m.vertices, m.faces, camera());
  EXPECT_TRUE(r.box.empty());
  EXPECT_TRUE(silhouette(r, camera(), 1).empty());
}

TEST(Match, TheColourEnergyIsLowestOnTheTrueBoundary) {
  // A red square on a blue ground; the model's mask 6 px too small.
  cv::Mat img(100, 100, CV_8UC3, cv::Scalar(200, 40, 20));
  cv::rectangle(img, {30, 30}, {69, 69}, cv::Scalar(20, 40, 200), cv::FILLED);
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8U);
  cv::rectangle(mask, {36, 36}, {63, 63}, 255, cv::FILLED);
  const ColourModel cm = colour_model(img, mask, 8, 12, 1);
  const Eigen::Vector2d n(1, 0);
  const double at_model = cm.energy(img, {63.5, 50.5}, n, 4), at_truth = cm.energy(img, {69.5, 50.5}, n, 4);
  const double beyond = cm.energy(img, {75.5, 50.5}, n, 4);
  EXPECT_LT(at_truth, at_model);
  EXPECT_LT(at_truth, beyond);
}
