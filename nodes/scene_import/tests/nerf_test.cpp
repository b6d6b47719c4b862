// NeRF / Instant-NGP transforms.json: OpenGL camera->world poses become ours.
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::scene_import;

TEST(Nerf, ExportImportKeepsCameras) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene();
  test::write_images(s, tmp.path());
  export_nerf(s, tmp / "transforms.json");
  ImportOptions o;
  o.normalise = false;
  const Imported r = import_scene(tmp.path(), o);
  EXPECT_EQ(r.format, Format::Nerf);
  EXPECT_EQ(r.detected_from, "transforms.json");
  ASSERT_EQ(r.scene.cameras.size(), s.cameras.size());
  EXPECT_TRUE(r.scene.points.empty());
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const auto &a = s.cameras[i], &b = r.scene.cameras[i];
    EXPECT_LT((a.R - b.R).norm(), 1e-12) << i;
    EXPECT_LT((a.t - b.t).norm(), 1e-12) << i;
    EXPECT_EQ(a.fx, b.fx);
    EXPECT_EQ(a.cx, b.cx);
    // Same projections of the scene's points, which the file does not hold.
    for (const auto& p : s.points) {
      Eigen::Vector2d pa, pb;
      if (a.project(p.X, pa)) {
        ASSERT_TRUE(b.project(p.X, pb));
        ASSERT_LT((pa - pb).norm(), 1e-9);
      }
    }
  }
  // Without points normalisation uses the camera spread.
  EXPECT_NO_THROW(import_scene(tmp.path(), ImportOptions{}));
}

// Blender-synthetic style: camera_angle_x only, file_path without extension,
// identity pose = camera at the origin looking down -Z with +Y up.
TEST(Nerf, ConventionsByHand) {
  test::TempDir tmp;
  fs::create_directories(tmp / "train");
  cv::imwrite((tmp / "train/r_0.png").string(), cv::Mat(80, 100, CV_8UC3, cv::Scalar::all(1)));
  std::ofstream(tmp / "transforms_train.json") << R"({"camera_angle_x": 1.0, "frames": [{"file_path": "./train/r_0",
            "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  ImportOptions o;
  o.normalise = false;
  const Imported r = import_scene(tmp.path(), o);
  EXPECT_EQ(r.detected_from, "transforms_train.json");
  ASSERT_EQ(r.scene.cameras.size(), 1u);
  const auto& c = r.scene.cameras[0];
  EXPECT_EQ(c.width, 100);
  EXPECT_EQ(c.height, 80);
  EXPECT_DOUBLE_EQ(c.fx, 50 / std::tan(0.5));
  EXPECT_EQ(c.fy, c.fx);
  EXPECT_EQ(c.cx, 50);
  EXPECT_EQ(c.cy, 40);
  Eigen::Vector2d px;
  ASSERT_TRUE(c.project({0, 0, -5}, px));
  EXPECT_LT((px - Eigen::Vector2d(50, 40)).norm(), 1e-12);
  ASSERT_TRUE(c.project({1, 0, -5}, px));
  EXPECT_GT(px.x(), 50);  // world +X is to the right
  ASSERT_TRUE(c.project({0, 1, -5}, px));
  EXPECT_LT(px.y(), 40);                   // world +Y is up: above the centre
  EXPECT_FALSE(c.project({0, 0, 5}, px));  // behind
  ASSERT_EQ(r.images.size(), 1u);
}
