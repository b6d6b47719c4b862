// ibr.render.path through the real executor on the tiny synthetic street:
// frames, MP4 and per-frame PSNR against the truth drawn along the path.
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/data/view_camera.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_path/nodes.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/view/camera_path.h"

#include "ibrflow_test/preprocess_source.h"
#include "render_chain.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <set>

using namespace ibrflow;

namespace {

class PathNode : public ::testing::Test {
 protected:
  void SetUp() override {
    test::register_render_chain(rt.registry());
    register_render_path_nodes(rt.registry());
  }

  Graph chain(json params) {
    Graph g = test::render_chain(rt.dir());
    test::add_renderer(g, "path", "ibr.render.path", std::move(params), "");
    return g;
  }

  // Frames of `frames`, frames of the MP4 (by its count and by reading it)
  // and PSNR rows of `report` all number n; PSNRs finite and above `floor`.
  void expect_outputs(const RunResult& r, std::size_t n, double floor) {
    const auto frames = data::read_renders(rt.output(r, "path", "frames"));
    EXPECT_EQ(frames.frames.size(), n);
    EXPECT_EQ(frames.timing.frames, static_cast<int>(n));
    const Artifact video = rt.output(r, "path", "video");
    cv::VideoCapture cap((video.dir() / "path.mp4").string(), cv::CAP_FFMPEG);
    ASSERT_TRUE(cap.isOpened());
    EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_COUNT), static_cast<double>(n));
    std::size_t read = 0;
    for (cv::Mat f; cap.read(f); ++read) {
      EXPECT_EQ(f.cols, 128);
      EXPECT_EQ(f.rows, 96);
    }
    EXPECT_EQ(read, n);
    for (const auto& e : std::filesystem::directory_iterator(video.dir()))  // no temp file left
      EXPECT_TRUE(e.path().filename() == "path.mp4" || e.path().extension() == ".json") << e.path();
    const data::Metrics m = data::read_metrics(rt.output(r, "path", "report"));
    const data::MetricsTable* t = m.find_table("frames");
    ASSERT_NE(t, nullptr);
    ASSERT_EQ(t->rows.size(), n);
    double sum = 0;
    for (const auto& row : t->rows) {
      ASSERT_TRUE(row.at(3).is_number()) << json(row).dump();
      const double psnr = row.at(3).get<double>();
      EXPECT_TRUE(std::isfinite(psnr));
      EXPECT_GT(psnr, floor) << json(row).dump();
      EXPECT_GT(row.at(2).get<double>(), 0) << json(row).dump();  // frame_ms
      sum += psnr;
    }
    EXPECT_NEAR(*m.get("psnr_mean"), sum / static_cast<double>(n), 1e-9);
    EXPECT_EQ(*m.get("frames"), static_cast<double>(n));
  }

  test::Runtime rt;
};

double psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

}  // namespace

TEST_F(PathNode, IsDocumentedWithEveryRenderParamOnce) {
  const NodeType* t = rt.registry().find("ibr.render.path");
  ASSERT_NE(t, nullptr);
  test::expect_documented(*t);
  EXPECT_EQ(t->resources.gpus, 1) << "a cluster job of a renderer asks for a GPU";
  // Every method's params but timing, each once; method-specific ones say for which method.
  std::set<std::string> expected;
  for (auto m : render_ibr::kRenderMethods)
    for (const auto& s : render_ibr::node_param_table(m).specs())
      if (s.group != "timing") expected.insert(s.name);
  std::set<std::string> got;
  for (const auto& s : render_ibr::path_param_table().specs()) EXPECT_TRUE(got.insert(s.name).second) << s.name;
  EXPECT_EQ(got, expected);
  EXPECT_EQ(t->find_param("solver")->enabled_if_param, "method");
  EXPECT_EQ(t->find_param("solver")->enabled_if_values, (std::vector<json>{"SWARP", "Selective"}));
  EXPECT_EQ(t->find_param("proxy")->enabled_if_values, std::vector<json>{"ULR"});
  EXPECT_TRUE(t->find_param("views")->enabled_if_param.empty());
  EXPECT_EQ(t->default_params().at("method"), "Selective");
  EXPECT_EQ(t->default_params().at("fps"), 24.0);
  EXPECT_FALSE(t->find_input("labels")->required);
  EXPECT_EQ(t->find_output("frames")->type, DataType::Renders);
}

// The rebuilt street is the scene's: drawn at a training camera it is that
// camera's photo, so PSNR along any path is against the true street.
TEST_F(PathNode, TruthAtTheScenesOwnCamerasIsItsPhotos) {
  Graph g = test::render_chain(rt.dir());
  const RunResult r = rt.run(g, {"scene"});
  ASSERT_TRUE(r.ok());
  const Artifact a = rt.output(r, "scene", "scene");
  const data::Scene scene = data::read_scene(a);
  const auto spec = scene_synthetic::street_spec_of(scene);
  ASSERT_TRUE(spec.has_value());
  EXPECT_EQ(spec->width, 128);
  scene_synthetic::Renderer truth(scene_synthetic::build_street(*spec));
  for (std::size_t i : {std::size_t(0), scene.cameras.size() - 1}) {
    const cv::Mat photo = data::read_scene_image(a, scene.cameras[i]);
    EXPECT_GE(psnr(truth.render(scene.cameras[i]).rgb, photo), 50.0) << i;
  }
  data::Scene other = scene;
  other.extra.erase("synthetic");
  EXPECT_FALSE(scene_synthetic::street_spec_of(other).has_value());
}

// Default path (the 8 training cameras, 1 s apart, 7 s) at 2 fps: 15 frames;
// the frame at key k's time is the render node's render of training camera k.
TEST_F(PathNode, TrainingCameraPathMatchesTheRenderNodeAtKeys) {
  Graph g = chain({{"method", "FPLAN"}, {"fps", 2.0}});
  test::add_renderer(g, "render", "ibr.render.fplan", {{"timing_frames", 1}, {"warmup", 0}}, "scene");
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.find("path")->error << r.find("render")->error;
  expect_outputs(r, 15, 15.0);
  const auto path = data::read_renders(rt.output(r, "path", "frames"));
  const auto own = data::read_renders(rt.output(r, "render", "renders"));
  ASSERT_EQ(own.frames.size(), 8u);
  EXPECT_EQ(path.method, "FPLAN");
  EXPECT_EQ(path.extra.at("path").at("source"), "training cameras");
  for (std::size_t k = 0; k < own.frames.size(); ++k) {
    const auto& f = path.frames[2 * k];
    EXPECT_EQ(f.name, "frame_" + std::string(k < 5 ? "000" : "00") + std::to_string(2 * k));
    EXPECT_TRUE(f.camera.R.isApprox(own.frames[k].camera.R, 1e-12)) << k;
    EXPECT_GE(psnr(f.image, own.frames[k].image), 40.0) << k;
  }
}

TEST_F(PathNode, PathFileGivesFloorOfDurationTimesFpsPlusOneFrames) {
  Graph pre = test::render_chain(rt.dir());
  const RunResult s = rt.run(pre, {"scene"});
  ASSERT_TRUE(s.ok());
  const data::Scene scene = data::read_scene(rt.output(s, "scene", "scene"));
  view::CameraPath p;
  p.keys = {{0.0, data::to_view_camera(scene.cameras[1])},
            {0.5, data::to_view_camera(scene.cameras[3])},
            {1.25, data::to_view_camera(scene.cameras[5])}};
  view::write_camera_path(rt.dir() / "fly.json", p);
  const RunResult r = rt.run(chain({{"method", "PLAN"}, {"fps", 8.0}, {"path", "fly.json"}}));
  ASSERT_TRUE(r.ok()) << r.find("path")->error;
  expect_outputs(r, 11, 15.0);  // floor(1.25 * 8) + 1
  const auto frames = data::read_renders(rt.output(r, "path", "frames"));
  EXPECT_EQ(frames.extra.at("path").at("keyframes"), 3);
  EXPECT_EQ(frames.frames[4].camera.centre(), scene.cameras[3].centre());  // t = 0.5: key 1, exactly
}

TEST_F(PathNode, BadPathFileNamesTheFileAndTheField) {
  json j = {{"ibrflow_camera_path", 1},
            {"keyframes",
             {{{"time", 0.0},
               {"width", 128},
               {"height", 96},
               {"fx", 90},
               {"fy", 90},
               {"cx", 64},
               {"cy", 48},
               {"R", {1, 0, 0, 0, 1, 0, 0, 0, 1}},
               {"t", {0, 0, 0}}},
              {{"time", 1.0},
               {"width", 128},
               {"height", 96},
               {"fx", 90},
               {"fy", 90},
               {"cx", 64},
               {"cy", 48},
               {"R", {1, 0, 0, 0, 1, 0, 0, 0}},
               {"t", {0, 0, 0}}}}}};
  write_file_atomic(rt.dir() / "broken_path.json", j.dump());
  const RunResult r = rt.run(chain({{"method", "FPLAN"}, {"path", "broken_path.json"}}));
  ASSERT_FALSE(r.ok());
  const std::string e = r.find("path")->error;
  EXPECT_NE(e.find("broken_path.json: keyframes[1].R: needs 9 numbers"), std::string::npos) << e;
}

TEST_F(PathNode, SelectiveWithoutLabelsNamesThePort) {
  const RunResult r = rt.run(chain({{"fps", 1.0}}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("path")->error.find("'labels'"), std::string::npos) << r.find("path")->error;
}
