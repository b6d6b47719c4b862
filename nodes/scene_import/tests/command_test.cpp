// `ibrflow scene info|topview`, in process and through the built binary
// (which finds scene.so next to itself).
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/nodes.h"
#include "ibrflow/scene_import/topview.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using ::testing::HasSubstr;

namespace {

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string quote(const fs::path& p) {
  std::string q = "'";
  for (char c : p.string()) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The binary, with a developer's own plugin path kept out.
CliRun cli(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / ".stderr";
  const std::string cmd = "env -u IBRFLOW_PLUGIN_PATH " + quote(IBRFLOW_CLI_BIN) + " " + args + " 2>" + quote(err);
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  std::ifstream in(err);
  std::stringstream s;
  s << in.rdbuf();
  r.err = s.str();
  return r;
}

CliRun in_process(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  CliRun r;
  r.code = scene_command(args, out, err);
  r.out = out.str(), r.err = err.str();
  return r;
}

class SceneCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = test::make_scene();
    test::write_images(scene, tmp / "images");
    export_colmap_text(scene, tmp / "sparse");
  }
  test::TempDir tmp;
  data::Scene scene;
};

}  // namespace

TEST_F(SceneCommand, InfoJsonHasTheKeys) {
  const CliRun r = cli("scene info " + quote(tmp.path()) + " --json", tmp.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  for (const char* k : {"format", "views", "points", "mean_reprojection_error_px", "observations", "width", "height",
                        "mean_track_length", "points_per_view", "detected_from"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["format"], "colmap-text");
  EXPECT_EQ(j["detected_from"], "sparse/cameras.txt");
  EXPECT_EQ(j["views"], scene.cameras.size());
  EXPECT_EQ(j["points"], scene.points.size());
  EXPECT_LT(j["mean_reprojection_error_px"].get<double>(), 1e-6);
  EXPECT_EQ(j["points_per_view"].size(), scene.cameras.size());
}

TEST_F(SceneCommand, InfoText) {
  const CliRun r = in_process({"info", (tmp / "sparse").string(), "--format=colmap-text"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("format:           colmap-text (decided by cameras.txt)"));
  EXPECT_THAT(r.out, HasSubstr("views:            6"));
  EXPECT_THAT(r.out, HasSubstr("resolution:       160x120"));
  EXPECT_THAT(r.out, HasSubstr("points per view:  min "));
  EXPECT_THAT(r.out, HasSubstr("mean reprojection error: 0.000 px"));
}

TEST_F(SceneCommand, ExitCodes) {
  EXPECT_EQ(in_process({}).code, 1);
  EXPECT_EQ(in_process({"--help"}).code, 0);
  EXPECT_EQ(in_process({"frobnicate"}).code, 1);
  EXPECT_EQ(in_process({"info"}).code, 1);
  EXPECT_EQ(in_process({"info", tmp.path().string(), "--format", "obj"}).code, 1);
  EXPECT_EQ(in_process({"topview", tmp.path().string(), "x.png", "--size", "3"}).code, 1);
  fs::remove(tmp / "images" / "view_3.png");
  const CliRun bad = cli("scene info " + quote(tmp.path()), tmp.path());
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("images.txt line 11"));
  EXPECT_THAT(bad.err, HasSubstr("view_3.png' not found"));
}

TEST_F(SceneCommand, TopviewWritesAFittedPicture) {
  const fs::path png = tmp / "top.png";
  const CliRun r = cli("scene topview " + quote(tmp.path()) + " " + quote(png) + " --size 300", tmp.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const cv::Mat m = cv::imread(png.string());
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(std::max(m.cols, m.rows), 300);
  // No temp file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(tmp.path())) files += e.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(files, 1);
  EXPECT_EQ(in_process({"topview", tmp.path().string(), (tmp / "no-such-dir" / "t.png").string()}).code, 1);
}

TEST(TopView, LooksDownTheCamerasUp) {
  const data::Scene s = test::make_scene();
  const TopView v = draw_topview(s, 400);
  // The synthetic world has +Y down, like its cameras: up is -Y.
  EXPECT_GT(v.up.dot(Eigen::Vector3d(0, -1, 0)), 0.99);
  // The cameras look towards +Z on average: that is up the picture.
  EXPECT_GT(v.forward.z(), 0.9);
  // Everything fits, and a camera is drawn where it stands.
  for (const auto& c : s.cameras) {
    const Eigen::Vector2d p = v.pixel(c.centre());
    EXPECT_GE(p.x(), 0);
    EXPECT_GE(p.y(), 0);
    EXPECT_LT(p.x(), v.image.cols);
    EXPECT_LT(p.y(), v.image.rows);
    EXPECT_NE(v.image.at<cv::Vec3b>(static_cast<int>(p.y()), static_cast<int>(p.x())), cv::Vec3b(30, 30, 30));
  }
  // Cameras stand at -Z, in front of the points: low in the picture. Seen
  // from above, +X (the cameras' right) is to the right.
  EXPECT_GT(v.pixel(s.cameras[0].centre()).y(), v.pixel(Eigen::Vector3d::Zero()).y());
  EXPECT_GT(v.pixel(Eigen::Vector3d(1, 0, 0)).x(), v.pixel(Eigen::Vector3d::Zero()).x());
}

TEST(PluginCommand, ListedInHelp) {
  test::TempDir tmp;
  const CliRun r = cli("--help", tmp.path());
  EXPECT_EQ(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("Plugin commands:"));
  EXPECT_THAT(r.out, HasSubstr("scene info PATH"));
  const CliRun unknown = cli("sceen info x", tmp.path());
  EXPECT_EQ(unknown.code, 1);
}
