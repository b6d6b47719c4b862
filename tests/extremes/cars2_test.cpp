// The second half of the car chain at its extremes (issue "Cars, part 2"): a
// car cut by the image border and a car 100 m away go through alignment
// and morph to a finite result (the pose kept where nothing can be matched);
// ARAP far from the origin keeps its precision.
#include "ibrflow/mesh_morph/arap.h"
#include "ibrflow/mesh_morph/morph.h"
#include "ibrflow/pose_align/align.h"
#include "ibrflow/pose_align/raster.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace ibrflow;
using Eigen::Vector3d;

namespace {

data::TriMesh box_car() {  // 4.5 x 1.8 x 1.45, origin at the ground contact's centre
  data::TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? 2.25 : -2.25, i & 2 ? 0.9 : -0.9, i & 4 ? 1.45 : 0.0});
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

data::Camera camera(double x, int w = 320, int h = 240) {
  data::Camera c;
  c.name = "v" + std::to_string(static_cast<int>(x * 10));
  c.width = w, c.height = h, c.fx = c.fy = 0.7 * w, c.cx = 0.5 * w, c.cy = 0.5 * h;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // looking +y, z up
  c.t = -c.R * Vector3d(x, -8, 1.2);
  return c;
}

// A light car over a textured dark ground, seen by `c`.
pose_align::ViewImage view_of(const data::TriMesh& car, const Eigen::Matrix4d& T, const data::Camera& c,
                              const pose_align::AlignOptions& o) {
  std::vector<Vector3d> w;
  for (const auto& v : car.vertices) w.push_back((T * v.homogeneous()).head<3>());
  cv::Mat img(c.height, c.width, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(img, cv::RNG::UNIFORM, 40, 90);
  cv::GaussianBlur(img, img, {0, 0}, 2.0);
  img.setTo(cv::Scalar(200, 190, 180), pose_align::rasterize(w, car.faces, c).mask);
  return pose_align::prepare_view(img, c, o);
}

Eigen::Matrix4d at(double x, double y) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = x, T(1, 3) = y;
  return T;
}

}  // namespace

TEST(Cars2, ACarCutByTheBorderAlignsOnItsFreeSides) {
  const data::TriMesh car = box_car();
  pose_align::AlignOptions o;
  o.free_scale = false;                      // three close views: depth and scale would trade
  const Eigen::Matrix4d truth = at(5.5, 0);  // its right half beyond the border of the middle view
  std::vector<pose_align::ViewImage> images;
  for (double x : {0.0, 1.0, 2.0}) images.push_back(view_of(car, truth, camera(x), o));
  std::vector<const pose_align::ViewImage*> views;
  for (const auto& v : images) views.push_back(&v);
  const pose_align::AlignResult r = pose_align::align_object(car, 4.5, at(5.3, 0.1), views, {}, o);
  ASSERT_TRUE(r.model_to_world.allFinite());
  if (r.ok) {
    const Eigen::Vector3d e = r.model_to_world.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>();
    EXPECT_LT(e.norm(), 0.2) << r.note;
  } else {
    EXPECT_TRUE(r.model_to_world.isApprox(at(5.3, 0.1)));
  }
}

TEST(Cars2, ACarAHundredMetresAwayStaysFiniteThroughAlignAndMorph) {
  const data::TriMesh car = box_car();
  const pose_align::AlignOptions o;
  const Eigen::Matrix4d truth = at(0, 100);
  std::vector<pose_align::ViewImage> images;
  for (double x : {-1.0, 0.0, 1.0}) images.push_back(view_of(car, truth, camera(x), o));
  std::vector<const pose_align::ViewImage*> views;
  for (const auto& v : images) views.push_back(&v);
  const pose_align::AlignResult r = pose_align::align_object(car, 4.5, at(0.2, 100), views, {}, o);
  ASSERT_TRUE(r.model_to_world.allFinite());
  if (!r.ok) {
    EXPECT_TRUE(r.model_to_world.isApprox(at(0.2, 100)));
  }
  const mesh_morph::MorphResult m = mesh_morph::morph_object(car, r.model_to_world, 4.5, views, {});
  for (const auto& v : m.mesh.vertices) ASSERT_TRUE(v.allFinite());
}

TEST(Cars2, ArapFarFromTheOriginKeepsARigidMotionExact) {
  data::TriMesh m = box_car();
  for (auto& v : m.vertices) v += Vector3d(1e6, -2e6, 50);
  std::vector<mesh_morph::ArapConstraint> cs;
  for (int i : {0, 3, 5, 6}) cs.push_back({i, m.vertices[static_cast<std::size_t>(i)] + Vector3d(0.1, 0, 0), 1.0});
  mesh_morph::ArapOptions o;
  o.iterations = 30;
  const mesh_morph::ArapResult r = mesh_morph::arap_deform(m, cs, o);
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    EXPECT_LT((r.vertices[i] - m.vertices[i] - Vector3d(0.1, 0, 0)).norm(), 1e-3) << i;
}
