// Bundler v0.3: its conventions (-Z forward, +Y up, centre-relative pixels)
// come out as ours, and a scene reads the same from Bundler and COLMAP.
#include "ibrflow/scene_import/bundler.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::scene_import;

namespace {

ImportOptions raw_opts() {
  ImportOptions o;
  o.normalise = false;
  o.load_images = false;
  return o;
}

}  // namespace

TEST(Bundler, AgreesWithColmap) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene();
  test::write_images(s, tmp / "b");  // list.txt names are relative to its folder
  export_bundler(s, tmp / "b");
  export_colmap_text(s, tmp / "c");
  test::write_images(s, tmp / "c" / "images");
  const Imported b = import_scene(tmp / "b", raw_opts()), c = import_scene(tmp / "c", raw_opts());
  EXPECT_EQ(b.format, Format::Bundler);
  EXPECT_EQ(b.detected_from, "bundle.out");
  ASSERT_EQ(b.scene.cameras.size(), c.scene.cameras.size());
  for (std::size_t i = 0; i < b.scene.cameras.size(); ++i) {
    const auto &x = b.scene.cameras[i], &y = c.scene.cameras[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_LT((x.R - y.R).norm(), 1e-12);
    EXPECT_LT((x.t - y.t).norm(), 1e-12);
    EXPECT_EQ(x.cx, y.cx);
    EXPECT_EQ(x.cy, y.cy);
    EXPECT_EQ(x.fx, y.fx);
  }
  ASSERT_EQ(b.scene.points.size(), c.scene.points.size());
  for (std::size_t i = 0; i < b.scene.points.size(); ++i) {
    const auto &p = b.scene.points[i], &q = c.scene.points[i];
    ASSERT_EQ(p.track.size(), q.track.size());
    for (std::size_t k = 0; k < p.track.size(); ++k) {
      Eigen::Vector2d pb, pc;
      ASSERT_TRUE(b.scene.cameras[static_cast<std::size_t>(p.track[k].view)].project(p.X, pb));
      ASSERT_TRUE(c.scene.cameras[static_cast<std::size_t>(q.track[k].view)].project(q.X, pc));
      EXPECT_LT((pb - pc).norm(), 1e-9);
      EXPECT_LT((p.track[k].xy - q.track[k].xy).norm(), 1e-9);
    }
  }
  EXPECT_LT(test::max_reprojection_error(b.scene), 1e-6);
}

// Written by hand in Bundler's terms: the camera at the origin with R = I
// looks down -Z; x_b right and y_b up from the image centre.
TEST(Bundler, ConventionsByHand) {
  test::TempDir tmp;
  cv::imwrite((tmp / "a.png").string(), cv::Mat(100, 200, CV_8UC3, cv::Scalar::all(9)));
  std::ofstream(tmp / "list.txt") << "a.png 0 100\n";
  // Points straight ahead, to the right and above, each seen where Bundler says.
  std::ofstream(tmp / "bundle.out") << "# Bundle file v0.3\n1 3\n100 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n"
                                       "0 0 -5\n255 0 0\n1 0 0 0 0\n"
                                       "1 0 -5\n0 255 0\n1 0 1 20 0\n"
                                       "0 1 -5\n0 0 255\n1 0 2 0 20\n";
  const Imported r = import_scene(tmp.path(), raw_opts());
  ASSERT_EQ(r.scene.cameras.size(), 1u);
  const auto& c = r.scene.cameras[0];
  EXPECT_EQ(c.width, 200);
  EXPECT_EQ(c.cx, 100);
  EXPECT_EQ(c.cy, 50);
  EXPECT_EQ(c.R, Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()));
  const Eigen::Vector2d expected[] = {{100, 50}, {120, 50}, {100, 30}};  // above = smaller y for us
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector2d px;
    double depth = 0;
    ASSERT_TRUE(c.project(r.scene.points[static_cast<std::size_t>(i)].X, px, &depth));
    EXPECT_GT(depth, 0);
    EXPECT_LT((px - expected[i]).norm(), 1e-12) << i;
    EXPECT_LT((r.scene.points[static_cast<std::size_t>(i)].track[0].xy - expected[i]).norm(), 1e-12) << i;
  }
}

TEST(Bundler, RadialDistortionIsUndistorted) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene();
  test::write_images(s, tmp.path());
  BundlerModel m = bundler_from_scene(s);
  // Bundler's own forward model, on p = -P / P.z in its camera frame.
  for (auto& c : m.cameras) c.k1 = -0.15, c.k2 = 0.03;
  for (std::size_t i = 0; i < m.points.size(); ++i)
    for (auto& v : m.points[i].views) {
      const auto& c = m.cameras[static_cast<std::size_t>(v.camera)];
      const Eigen::Vector3d P = c.R * m.points[i].X + c.t;
      const Eigen::Vector2d p = -P.head<2>() / P.z();
      const double r2 = p.squaredNorm(), rad = 1 + c.k1 * r2 + c.k2 * r2 * r2;
      v.x = c.f * rad * p.x(), v.y = c.f * rad * p.y();
    }
  write_bundler(m, tmp.path());
  const Imported r = import_scene(tmp / "bundle.out", raw_opts());
  EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6);
  EXPECT_EQ(r.scene.extra["camera_models"], json::array({"BUNDLER"}));
}

TEST(Bundler, UnreconstructedCamerasAreLeftOut) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene();
  test::write_images(s, tmp.path());
  BundlerModel m = bundler_from_scene(s);
  m.cameras[1].f = 0;
  write_bundler(m, tmp.path());
  const Imported r = import_scene(tmp.path(), raw_opts());
  EXPECT_EQ(r.scene.cameras.size(), s.cameras.size() - 1);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("f = 0"), std::string::npos) << r.warnings[0];
  EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6);
}

TEST(Bundler, RefusesWhatItCannotWrite) {
  data::Scene s = test::make_scene();
  s.cameras[2].cx += 3;
  const std::string e = test::data_error([&] { bundler_from_scene(s); });
  EXPECT_NE(e.find("camera 2"), std::string::npos) << e;
  EXPECT_NE(e.find("principal point"), std::string::npos) << e;
}
