// Fusion of depth maps with a known answer: exact maps of a plane from
// three cameras fuse into points on the plane, each seen by every camera
// that agrees; a map that disagrees adds nothing.
#include "ibrflow/mvs/fuse.h"
#include "plane_views.h"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace ibrflow;
using namespace ibrflow::mvs;
using namespace ibrflow::test;

namespace {

MapView exact_map(const Plane& p, const data::Camera& c, int view) {
  MapView m;
  m.view = view;
  m.camera = c;
  p.render(c, &m.depth);
  const Vector3d facing = p.n;  // the plane's normal faces the cameras (z < 0 towards them)
  m.normal = cv::Mat(
      c.height, c.width, CV_32FC3,
      cv::Scalar(static_cast<float>(facing.x()), static_cast<float>(facing.y()), static_cast<float>(facing.z())));
  m.cost = cv::Mat(c.height, c.width, CV_32F, cv::Scalar(0.1));
  return m;
}

}  // namespace

TEST(Fuse, ConsistentMapsOfAPlaneGiveItsPointsOnce) {
  const Plane p;
  const std::vector<data::Camera> cams = {camera_at({-0.4, 0, 0}, "a"), camera_at({0, 0, 0}, "b"),
                                          camera_at({0.4, 0, 0}, "c")};
  std::vector<MapView> maps;
  for (int v = 0; v < 3; ++v) maps.push_back(exact_map(p, cams[static_cast<std::size_t>(v)], v));
  FuseStats st;
  const auto points = fuse(maps, cams, {}, FuseOptions{}, &st);
  ASSERT_GT(points.size(), static_cast<std::size_t>(kW * kH / 2));
  EXPECT_LT(points.size(), static_cast<std::size_t>(kW * kH * 3 / 2)) << "agreeing pixels are consumed";
  double worst = 0;
  for (const auto& q : points) {
    worst = std::max(worst, std::abs(p.n.dot(q.X - p.p0)));
    ASSERT_GE(q.track.size(), 2U);
    for (const auto& o : q.track) {
      Eigen::Vector2d px;
      ASSERT_TRUE(cams[static_cast<std::size_t>(o.view)].project(q.X, px));
      EXPECT_LT((px - o.xy).norm(), 1e-6);
    }
  }
  EXPECT_LT(worst, 0.005) << "within half a centimetre of the plane at 5 m";
  EXPECT_GT(st.mean_track, 2.5);
}

TEST(Fuse, AMapThatDisagreesAddsNothing) {
  const Plane p;
  const std::vector<data::Camera> cams = {camera_at({0, 0, 0}, "a"), camera_at({0.4, 0, 0}, "b")};
  std::vector<MapView> maps = {exact_map(p, cams[0], 0), exact_map(p, cams[1], 1)};
  maps[1].depth *= 1.2;  // 20 % too far everywhere
  EXPECT_TRUE(fuse(maps, cams, {}, FuseOptions{}).empty());
  FuseOptions alone;
  alone.min_views = 1;
  EXPECT_GT(fuse(maps, cams, {}, alone).size(), static_cast<std::size_t>(kW * kH)) << "min_views 1 keeps every pixel";
  maps[1].depth /= 1.2;
  maps[1].cost.setTo(0.9);  // confident nowhere
  EXPECT_TRUE(fuse(maps, cams, {}, FuseOptions{}).empty());
}

TEST(Fuse, MapsThatDoNotFitTheirCamerasAreRefused) {
  const Plane p;
  const std::vector<data::Camera> cams = {camera_at({0, 0, 0}, "a")};
  MapView m = exact_map(p, cams[0], 0);
  m.view = 3;
  EXPECT_THROW(fuse({m}, cams, {}, FuseOptions{}), std::invalid_argument);
  m.view = 0;
  m.cost = cv::Mat(5, 5, CV_32F);
  EXPECT_THROW(fuse({m}, cams, {}, FuseOptions{}), std::invalid_argument);
}
