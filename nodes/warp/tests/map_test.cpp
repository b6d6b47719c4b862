// Superpixel maps and patches of all three methods against closed forms.
#include "warp_fixture.h"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace warp_test;

namespace {

const cv::Rect kBox(60, 40, 20, 16);

struct Mapped {
  SourceView view;
  SwarpSystem swarp;
  SuperpixelMap map;
};

Mapped map_one(const SuperpixelGeometry& g, Method m, const data::Camera& dst, const WarpOptions& o = {}) {
  Mapped r;
  r.view = one_superpixel_view(source_camera(), g);
  r.swarp = SwarpSystem(g, r.view.camera, o, Solver::Prefactored);
  r.map = map_superpixel(r.view, 0, m, dst, &r.swarp);
  return r;
}

std::vector<Eigen::Vector2d> pixels_of(const cv::Rect& b) {
  std::vector<Eigen::Vector2d> px;
  for (int y = b.y; y < b.y + b.height; ++y)
    for (int x = b.x; x < b.x + b.width; ++x) px.emplace_back(x + 0.5, y + 0.5);
  return px;
}

Eigen::Vector3d to_double(const std::array<float, 3>& v) { return {v[0], v[1], v[2]}; }

}  // namespace

TEST(Map, PlanIsExactOnItsPlane) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3, 40, {1, 2, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  const Mapped m = map_one(g, Method::PLAN, dst);
  ASSERT_TRUE(m.map.valid());
  EXPECT_EQ(m.map.method(), Method::PLAN);
  for (const auto& s : g.samples) {
    const auto q = m.map.map(s.xy);
    ASSERT_TRUE(q);
    const Eigen::Vector3d t = true_map(src, dst, plane, s.xy);
    EXPECT_NEAR((q->head<2>() - t.head<2>()).norm(), 0, 1e-9);
    EXPECT_NEAR(q->z(), t.z(), 1e-9);
  }
  // It agrees with the homography away from the samples too.
  const auto H = plane_homography(src, dst, plane.n, plane.d);
  ASSERT_TRUE(H);
  const Eigen::Vector3d h = *H * Eigen::Vector3d(5, 110, 1);
  const auto far = m.map.map({5, 110});
  ASSERT_TRUE(far);
  EXPECT_NEAR(far->x(), h.x() / h.z(), 1e-9);
  EXPECT_NEAR(far->y(), h.y() / h.z(), 1e-9);
}

TEST(Map, FplanIsExactForAFrontoParallelPlane) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3.5, 0);
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 4);
  g.plane.flags = data::kFrontoValid;  // FPLAN needs no RANSAC plane
  const Mapped m = map_one(g, Method::FPLAN, dst);
  ASSERT_TRUE(m.map.valid());
  for (const auto& px : pixels_of(kBox)) {
    const auto q = m.map.map(px);
    ASSERT_TRUE(q);
    EXPECT_NEAR((q->head<2>() - true_map(src, dst, plane, px).head<2>()).norm(), 0, 1e-9);
  }
  // A tilted superpixel's FPLAN uses its median depth, not its plane.
  const TruePlane tilted = plane_through(src, {70, 48}, 3.5, 40);
  SuperpixelGeometry gt = plane_superpixel(src, kBox, tilted, 5);
  const Mapped mt = map_one(gt, Method::FPLAN, dst);
  ASSERT_TRUE(mt.map.valid());
  const auto at_identity = map_superpixel(mt.view, 0, Method::FPLAN, src, nullptr).map({61, 41});
  ASSERT_TRUE(at_identity);
  EXPECT_NEAR(at_identity->z(), gt.plane.median_depth, 1e-12);
}

TEST(Map, SwarpFollowsThePlaneInsideTheBox) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3, 20, {1, 1, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 5);
  WarpOptions light;  // so the samples, not the shape term, decide
  light.shape_weight = 0.01;
  const Mapped m = map_one(g, Method::SWARP, dst, light);
  ASSERT_TRUE(m.map.valid());
  for (const auto& px : pixels_of(kBox)) {
    const auto q = m.map.map(px);
    ASSERT_TRUE(q);
    // Border pixels lie beyond the outermost samples: extrapolated.
    EXPECT_LT((q->head<2>() - true_map(src, dst, plane, px).head<2>()).norm(), 0.25);
  }
  // Outside the grown box (2 px) there is no mesh.
  EXPECT_TRUE(m.map.map({58.0, 38.0}));
  EXPECT_FALSE(m.map.map({57.9, 45.0}));
  EXPECT_FALSE(m.map.map({70.0, 58.1}));
}

TEST(Map, IdentityTargetMapsEveryPixelToItself) {
  const data::Camera src = source_camera();
  const TruePlane plane = plane_through(src, {70, 48}, 3, 30);
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 4);
  for (Method method : {Method::FPLAN, Method::PLAN, Method::SWARP}) {
    const Mapped m = map_one(g, method, src);
    ASSERT_TRUE(m.map.valid()) << to_string(method);
    for (const auto& px : pixels_of(kBox)) {
      const auto q = m.map.map(px);
      ASSERT_TRUE(q);
      EXPECT_NEAR((q->head<2>() - px).norm(), 0, 1e-9) << to_string(method);
    }
  }
}

TEST(Map, ValidityFollowsThePlaneFlags) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane_through(src, {70, 48}, 3, 10), 3);
  g.plane.flags = data::kFrontoValid;
  EXPECT_TRUE(map_one(g, Method::FPLAN, dst).map.valid());
  EXPECT_FALSE(map_one(g, Method::PLAN, dst).map.valid());
  g.plane.flags = data::kPlaneValid;
  EXPECT_FALSE(map_one(g, Method::FPLAN, dst).map.valid());
  EXPECT_TRUE(map_one(g, Method::PLAN, dst).map.valid());
  g.plane.flags = data::kPlaneValid | data::kFrontoValid;
  g.plane.median_depth = 0;
  EXPECT_FALSE(map_one(g, Method::FPLAN, dst).map.valid());
  g.samples.clear();
  const Mapped none = map_one(g, Method::SWARP, dst);
  EXPECT_FALSE(none.map.valid());
  EXPECT_FALSE(none.map.map({70, 48}));
  EXPECT_TRUE(none.map.patch().vertices.empty());
}

TEST(Map, GrazingPlanesAndPlanesThroughTheCentreAreNotValid) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const Eigen::Vector2d centre(70, 48);  // the grown box's centre
  const Eigen::Vector3d ray((centre.x() - src.cx) / src.fx, (centre.y() - src.cy) / src.fy, 1);
  // A normal at 89 degrees to the ray through the box centre.
  const Eigen::Vector3d side = ray.cross(Eigen::Vector3d(0, 1, 0)).normalized();
  for (double deg : {89.0, 87.0}) {
    const double a = deg * std::numbers::pi / 180.0;
    const Eigen::Vector3d n = -(std::cos(a) * ray.normalized() + std::sin(a) * side);
    SuperpixelGeometry g;
    g.bbox = kBox;
    g.plane.n = n;
    g.plane.d = -n.dot(4.0 * ray);
    g.plane.flags = data::kPlaneValid;
    const Mapped m = map_one(g, Method::PLAN, dst);
    EXPECT_EQ(m.map.valid(), deg < 88) << deg;
    const Patch p = m.map.patch();
    EXPECT_TRUE(finite(p));
    if (m.map.valid()) {
      ASSERT_EQ(p.vertices.size(), 4u);
      for (const auto& v : p.vertices) EXPECT_GT(v.source[2], 0);
    }
  }
  SuperpixelGeometry g = plane_superpixel(src, kBox, plane_through(src, {70, 48}, 3, 10), 3);
  g.plane.d = 1e-14;
  const Mapped m = map_one(g, Method::PLAN, dst);
  EXPECT_FALSE(m.map.valid());
  EXPECT_FALSE(m.map.map({70, 48}));
  EXPECT_TRUE(m.map.patch().vertices.empty());
}

TEST(Map, TargetBehindTheSuperpixelMapsNothing) {
  const data::Camera src = source_camera();
  const Eigen::Matrix3d back = rotation({0, 1, 0}, 180);
  const data::Camera dst = camera("dst", back * src.R, back * src.t + Eigen::Vector3d(0, 0, -10));
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane_through(src, {70, 48}, 3, 15), 4);
  for (Method method : {Method::FPLAN, Method::PLAN}) {
    const Mapped m = map_one(g, method, dst);
    ASSERT_TRUE(m.map.valid());  // drawable: GL clips what is behind
    for (const auto& px : pixels_of(kBox)) EXPECT_FALSE(m.map.map(px));
    const Patch p = m.map.patch();
    EXPECT_TRUE(finite(p));
    for (const auto& v : p.vertices) EXPECT_LT(v.target[2], 0);
  }
  EXPECT_FALSE(map_one(g, Method::SWARP, dst).map.valid());
}

TEST(Patch, PlanarCornersAgreeWithMap) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3, 35, {1, 1, 0});
  const SuperpixelGeometry g = plane_superpixel(src, kBox, plane, 4);
  for (Method method : {Method::FPLAN, Method::PLAN}) {
    const Mapped m = map_one(g, method, dst);
    const Patch p = m.map.patch();
    EXPECT_EQ(p.grid, 2);
    EXPECT_EQ(p.method, method);
    EXPECT_EQ(p.superpixel, 0);
    ASSERT_EQ(p.vertices.size(), 4u);
    const Eigen::Vector2d corners[] = {{58, 38}, {82, 38}, {58, 58}, {82, 58}};
    for (int k = 0; k < 4; ++k) {
      const auto q = m.map.map(corners[k]);
      ASSERT_TRUE(q);
      const Eigen::Vector3d t = to_double(p.vertices[static_cast<std::size_t>(k)].target);
      const Eigen::Vector3d s = to_double(p.vertices[static_cast<std::size_t>(k)].source);
      EXPECT_NEAR((dst.project_camera(t) - q->head<2>()).norm(), 0, 1e-3);
      EXPECT_NEAR(t.z(), q->z(), 1e-5 * q->z());
      EXPECT_NEAR((s.head<2>() / s.z() - corners[k]).norm(), 0, 1e-4);
    }
  }
}

TEST(Patch, SwarpVerticesAgreeWithMap) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const TruePlane plane = plane_through(src, {70, 48}, 3, 20);
  WarpOptions o;
  o.grid = 5;
  const Mapped m = map_one(plane_superpixel(src, kBox, plane, 5), Method::SWARP, dst, o);
  const Patch p = m.map.patch();
  EXPECT_EQ(p.grid, 5);
  ASSERT_EQ(p.vertices.size(), 25u);
  for (std::size_t k = 0; k < 25; ++k) {
    const Eigen::Vector2d rest = m.swarp.rest()[k];
    const auto q = m.map.map(rest);
    ASSERT_TRUE(q);
    const Eigen::Vector3d t = to_double(p.vertices[k].target);
    EXPECT_NEAR((dst.project_camera(t) - q->head<2>()).norm(), 0, 1e-3);
    EXPECT_NEAR(t.z(), q->z(), 1e-5 * q->z());
    EXPECT_EQ(to_double(p.vertices[k].source), Eigen::Vector3d(rest.x(), rest.y(), 1));
  }
}

TEST(Map, BadArgumentsThrow) {
  const data::Camera src = source_camera(), dst = target_camera(src);
  const SourceView view = one_superpixel_view(src, plane_superpixel(src, kBox, plane_through(src, {70, 48}, 3, 0), 2));
  EXPECT_THROW(map_superpixel(view, 0, Method::SWARP, dst, nullptr), std::invalid_argument);
  EXPECT_THROW(map_superpixel(view, 1, Method::PLAN, dst, nullptr), std::invalid_argument);
  EXPECT_THROW(map_superpixel(view, 0, Method::PLAN, dst, nullptr, -1), std::invalid_argument);
  // The planar box follows expand_px.
  const Patch p = map_superpixel(view, 0, Method::FPLAN, dst, nullptr, 0).patch();
  ASSERT_EQ(p.vertices.size(), 4u);
  EXPECT_NEAR(p.vertices[0].source[0] / p.vertices[0].source[2], 60, 1e-4);
}
