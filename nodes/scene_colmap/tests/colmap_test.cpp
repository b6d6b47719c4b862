#include "ibrflow/data/scene.h"
#include "ibrflow/scene_colmap/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "../subprocess.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <random>
#include <thread>

using namespace ibrflow;
namespace fs = std::filesystem;

namespace {

const fs::path kCastle = fs::path(IBRFLOW_SHARED_DIR) / "data" / "sceaux-castle" / "images";

Graph colmap_graph(const fs::path& images, json extra = json::object()) {
  Graph g;
  g.id = "colmap-test";
  json p = {{"images", images.string()}};
  p.update(extra);
  g.nodes.push_back(test::node("sfm", "ibr.scene.colmap", p));
  return g;
}

struct ColmapTest : ::testing::Test {
  test::Runtime rt;
  void SetUp() override { scene_colmap::register_scene_colmap_nodes(rt.registry()); }
};

}  // namespace

TEST_F(ColmapTest, DefaultsAreTheParamsStruct) {
  test::expect_struct_defaults(rt.registry(), "ibr.scene.colmap", scene_colmap::param_table());
  const NodeType* t = rt.registry().find("ibr.scene.colmap");
  EXPECT_FALSE(t->find_param("colmap")->invalidates);
  EXPECT_FALSE(t->find_param("threads")->invalidates);
}

TEST_F(ColmapTest, MissingExecutableIsAClearError) {
  fs::create_directories(rt.dir() / "photos");
  for (int i = 0; i < 2; ++i)
    cv::imwrite((rt.dir() / "photos" / (std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_8UC3));
  const auto r = rt.run(colmap_graph(rt.dir() / "photos", {{"colmap", "/nonexistent/colmap"}}));
  ASSERT_EQ(r.find("sfm")->state, NodeState::Failed);
  EXPECT_NE(r.find("sfm")->error.find("'/nonexistent/colmap' not found"), std::string::npos) << r.find("sfm")->error;
  EXPECT_NE(r.find("sfm")->error.find("colmap' package"), std::string::npos);
}

TEST_F(ColmapTest, TooFewPhotosIsAClearError) {
  fs::create_directories(rt.dir() / "one");
  cv::imwrite((rt.dir() / "one" / "a.png").string(), cv::Mat(8, 8, CV_8UC3));
  const auto r = rt.run(colmap_graph(rt.dir() / "one"));
  EXPECT_NE(r.find("sfm")->error.find("holds 1 photos"), std::string::npos) << r.find("sfm")->error;
}

TEST_F(ColmapTest, UnrelatedPhotosFailRegistrationClearly) {
  if (scene_colmap::find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  fs::create_directories(rt.dir() / "noise");
  std::mt19937 rng(3);
  for (int i = 0; i < 3; ++i) {
    cv::Mat m(96, 128, CV_8UC3);
    for (auto it = m.begin<cv::Vec3b>(); it != m.end<cv::Vec3b>(); ++it)
      *it = cv::Vec3b(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()));
    cv::imwrite((rt.dir() / "noise" / (std::to_string(i) + ".png")).string(), m);
  }
  const auto r = rt.run(colmap_graph(rt.dir() / "noise"));
  ASSERT_EQ(r.find("sfm")->state, NodeState::Failed);
  EXPECT_NE(r.find("sfm")->error.find("registered only 0 of 3"), std::string::npos) << r.find("sfm")->error;
}

TEST_F(ColmapTest, CastleRegistersEveryPhotoBelowOnePixel) {
  if (!fs::exists(kCastle)) GTEST_SKIP() << "shared data absent: " << kCastle;
  if (scene_colmap::find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  // Features at 640 px instead of the photos' 1024: the same registration
  // at a fraction of the CI time.
  const auto r = rt.run(colmap_graph(kCastle, {{"max_image_size", 640}}));
  ASSERT_TRUE(r.ok()) << r.find("sfm")->error;
  const Artifact a = rt.output(r, "sfm", "scene");
  const data::Scene s = data::read_scene(a);
  const data::SceneSummary sum = data::summarize(s);
  std::printf("castle via COLMAP: %d views, %zu points, mean track %.2f, mean reprojection %.3f px, %.1f s\n",
              sum.views, sum.points, sum.mean_track_length, sum.mean_reprojection_error_px, r.find("sfm")->wall_s);
  EXPECT_EQ(sum.views, 11);
  EXPECT_LT(sum.mean_reprojection_error_px, 1.0);
  EXPECT_GT(sum.points, 1000u);
  EXPECT_TRUE(a.has_file("colmap/log.txt"));
  EXPECT_TRUE(a.has_file("colmap/sparse/points3D.bin"));
  for (const auto& c : s.cameras) EXPECT_FALSE(read_scene_image(a, c).empty());
}

TEST_F(ColmapTest, CancellingStopsColmap) {
  if (!fs::exists(kCastle)) GTEST_SKIP() << "shared data absent: " << kCastle;
  if (scene_colmap::find_executable("colmap").empty()) GTEST_SKIP() << "colmap not installed";
  Cache cache(rt.dir() / "cache2");
  Executor ex(rt.registry(), cache);
  CancelToken token;
  RunOptions o;
  o.cancel = &token;
  std::thread stop([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    token.cancel();
  });
  const auto r = ex.run(colmap_graph(kCastle), o);
  stop.join();
  EXPECT_EQ(r.find("sfm")->state, NodeState::Cancelled);
}
