// Names, make_source_view's grouping and errors, relative poses, homographies.
#include "warp_fixture.h"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace warp_test;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

struct Inputs {
  data::Camera camera = source_camera();
  data::SuperpixelView seg;
  data::DepthSampleView samples;
  data::PlaneView planes;
};

Inputs three_superpixels() {
  Inputs in;
  in.seg.name = in.samples.name = in.planes.name = in.camera.name;
  for (int i = 0; i < 3; ++i) {
    data::Superpixel s;
    s.id = i;
    s.bbox = cv::Rect(10 * i, 5, 8, 6);
    in.seg.superpixels.push_back(s);
    data::SuperpixelPlane p;
    p.median_depth = 1.0 + i;
    p.flags = data::kFrontoValid;
    in.planes.planes.push_back(p);
  }
  // Out of order, one synthetic, none for superpixel 1.
  for (const auto& [id, flags] : {std::pair{2, 0}, {0, 0}, {2, int(data::kSampleSynthetic)}}) {
    data::DepthSample d;
    d.superpixel = id;
    d.xy = {10.0 * id + 1, 6};
    d.depth = 3;
    d.flags = flags;
    in.samples.samples.push_back(d);
  }
  in.samples.superpixels = 3;
  return in;
}

SourceView make(const Inputs& in) { return make_source_view(in.camera, in.seg, in.samples, in.planes); }

}  // namespace

TEST(Names, RoundTripAndRejectUnknown) {
  for (Method m : {Method::FPLAN, Method::PLAN, Method::SWARP}) EXPECT_EQ(method_from_string(to_string(m)), m);
  for (Solver s : {Solver::PerFrame, Solver::Prefactored}) EXPECT_EQ(solver_from_string(to_string(s)), s);
  EXPECT_EQ(to_string(Method::SWARP), "SWARP");
  EXPECT_EQ(to_string(Solver::PerFrame), "per_frame");
  EXPECT_FALSE(method_from_string("swarp"));
  EXPECT_FALSE(method_from_string(""));
  EXPECT_FALSE(solver_from_string("Prefactored"));
}

TEST(SourceView, GroupsSamplesAndPairsPlanesAndBoxes) {
  const Inputs in = three_superpixels();
  const SourceView v = make(in);
  ASSERT_EQ(v.superpixels.size(), 3u);
  EXPECT_EQ(v.camera.name, "src");
  EXPECT_EQ(v.superpixels[0].samples.size(), 1u);
  EXPECT_EQ(v.superpixels[1].samples.size(), 0u);
  EXPECT_EQ(v.superpixels[2].samples.size(), 2u);
  EXPECT_EQ(v.superpixels[2].real_samples, 1);
  EXPECT_EQ(v.superpixels[0].real_samples, 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(v.superpixels[static_cast<std::size_t>(i)].bbox, cv::Rect(10 * i, 5, 8, 6));
    EXPECT_EQ(v.superpixels[static_cast<std::size_t>(i)].plane.median_depth, 1.0 + i);
    for (const auto& s : v.superpixels[static_cast<std::size_t>(i)].samples) EXPECT_EQ(s.superpixel, i);
  }
}

TEST(SourceView, ErrorsNameWhatDisagrees) {
  Inputs in = three_superpixels();
  in.planes.planes.pop_back();
  EXPECT_NE(error_of([&] { make(in); }).find("2 planes for 3 superpixels"), std::string::npos);

  in = three_superpixels();
  in.samples.samples[1].superpixel = 7;
  const std::string e = error_of([&] { make(in); });
  EXPECT_NE(e.find("depth sample 1 has superpixel 7"), std::string::npos) << e;
  EXPECT_NE(e.find("'src'"), std::string::npos) << e;

  in = three_superpixels();
  in.samples.samples[0].superpixel = -1;
  EXPECT_NE(error_of([&] { make(in); }).find("superpixel -1"), std::string::npos);

  in = three_superpixels();
  in.samples.superpixels = 5;
  EXPECT_NE(error_of([&] { make(in); }).find("samples are for 5 superpixels"), std::string::npos);

  in = three_superpixels();
  in.seg.superpixels[1].id = 2;
  EXPECT_NE(error_of([&] { make(in); }).find("index 1 has id 2"), std::string::npos);

  in = three_superpixels();
  in.seg.superpixels[2].bbox.width = 0;
  EXPECT_NE(error_of([&] { make(in); }).find("superpixel 2 has an empty bbox"), std::string::npos);

  in = three_superpixels();
  in.planes.name = "other";
  EXPECT_NE(error_of([&] { make(in); }).find("planes is for view 'other'"), std::string::npos);

  // Unknown count (0) and unnamed inputs are accepted.
  in = three_superpixels();
  in.samples.superpixels = 0;
  in.seg.name.clear();
  EXPECT_EQ(make(in).superpixels.size(), 3u);
}

TEST(Geometry, RelativePoseMapsSourceToTargetCameraCoordinates) {
  const data::Camera s = source_camera(), t = target_camera(s);
  const RelativePose p = relative_pose(s, t);
  EXPECT_NEAR((p.R * p.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(1, -2, 5)}) {
    const Eigen::Vector3d expected = t.to_camera(X);
    EXPECT_NEAR((p.R * s.to_camera(X) + p.t - expected).norm(), 0, 1e-12);
  }
  const RelativePose id = relative_pose(s, s);
  EXPECT_NEAR((id.R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(id.t.norm(), 0, 1e-12);
}

TEST(Geometry, HomographyEqualsUnprojectAndProject) {
  const data::Camera s = source_camera(), t = target_camera(s);
  const TruePlane plane = plane_through(s, {70, 50}, 3.0, 35, {1, 1, 0});
  const auto H = plane_homography(s, t, plane.n, plane.d);
  ASSERT_TRUE(H);
  for (const Eigen::Vector2d& px : {Eigen::Vector2d(70, 50), Eigen::Vector2d(10.5, 100.5), Eigen::Vector2d(150, 5)}) {
    const Eigen::Vector3d h = *H * Eigen::Vector3d(px.x(), px.y(), 1);
    const Eigen::Vector3d expected = true_map(s, t, plane, px);
    EXPECT_NEAR(h.x() / h.z(), expected.x(), 1e-9);
    EXPECT_NEAR(h.y() / h.z(), expected.y(), 1e-9);
  }
  // A scaled plane equation is the same plane.
  const auto H2 = plane_homography(s, t, 3 * plane.n, 3 * plane.d);
  ASSERT_TRUE(H2);
  EXPECT_NEAR((*H2 - *H).norm(), 0, 1e-9 * H->norm());
  // Identity target: the identity map.
  const auto I = plane_homography(s, s, plane.n, plane.d);
  ASSERT_TRUE(I);
  EXPECT_NEAR((*I / (*I)(2, 2) - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
}

TEST(Geometry, HomographyRejectsPlanesThroughTheSourceCentre) {
  const data::Camera s = source_camera(), t = target_camera(s);
  EXPECT_FALSE(plane_homography(s, t, {0, 0, 1}, 0.0));
  EXPECT_FALSE(plane_homography(s, t, {0, 0, 1}, 1e-14));
  EXPECT_FALSE(plane_homography(s, t, {0, 0, 0}, 1.0));
  EXPECT_FALSE(plane_homography(s, t, {0, 0, 1}, std::nan("")));
  EXPECT_TRUE(plane_homography(s, t, {0, 0, 1}, -1e-3));
}
