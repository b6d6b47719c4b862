// ibr.scene.import through the real registry, executor and cache.
#include "ibrflow/data/image_set.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow/scene_import/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "synth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using ::testing::HasSubstr;

namespace {

class ImportNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_scene_import_nodes(rt.registry());
    scene = test::make_scene({.views = 4, .points = 60});
    project = rt.dir() / "project";
    test::write_images(scene, project / "images");
    ColmapModel m = colmap_from_scene(scene);
    // A distorted camera, so the images the node writes are resampled ones.
    for (auto& c : m.cameras) c.model = "OPENCV", c.params.insert(c.params.end(), {-0.05, 0.01, 0, 0});
    write_colmap_binary(m, project / "sparse" / "0");
  }

  Graph graph(json params) {
    Graph g;
    g.id = "import";
    g.base_dir = rt.dir();
    g.nodes.push_back(test::node("imp", "ibr.scene.import", std::move(params)));
    return g;
  }

  test::Runtime rt;
  data::Scene scene;
  fs::path project;
};

}  // namespace

TEST_F(ImportNode, DefaultsAreTheParamsStruct) {
  test::expect_struct_defaults(rt.registry(), "ibr.scene.import", param_table());
  const ParamSpec* format = rt.registry().find("ibr.scene.import")->find_param("format");
  ASSERT_NE(format, nullptr);
  for (const auto& [name, f] : format_names()) EXPECT_EQ(format_from_string(name), f) << name;
  EXPECT_EQ(format->choices.size(), format_names().size());
}

TEST_F(ImportNode, WritesWhatImportReads) {
  const RunResult r = rt.run(graph({{"path", "project"}}));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Artifact a = rt.output(r, "imp", "scene");
  ASSERT_FALSE(a.verify().has_value());
  const data::Scene got = data::read_scene(a);
  const Imported want = import_scene(project);
  // points.ply keeps the per-point error as float; everything else exactly.
  data::Scene w = want.scene;
  for (auto& p : w.points) p.error = static_cast<float>(p.error);
  test::expect_same_scene(got, w);
  EXPECT_EQ(got.format, "colmap-bin");
  EXPECT_EQ(got.extra["format"], "colmap-bin");
  EXPECT_EQ(got.extra["detected_from"], "sparse/0/cameras.bin");
  EXPECT_TRUE(got.extra["warnings"].is_array());
  EXPECT_TRUE(got.extra["undistorted"].get<bool>());
  ASSERT_EQ(want.images.size(), got.cameras.size());
  for (std::size_t i = 0; i < got.cameras.size(); ++i)
    EXPECT_EQ(cv::norm(data::read_scene_image(a, got.cameras[i]), want.images[i], cv::NORM_INF), 0) << i;
  EXPECT_FALSE(rt.progress().empty());
  // The folder's content is the key: unchanged, the second run is a hit.
  EXPECT_TRUE(rt.run(graph({{"path", "project"}})).nodes[0].cache_hit);
}

TEST_F(ImportNode, ParamsReachTheImport) {
  fs::rename(project / "images", rt.dir() / "elsewhere");
  const RunResult r = rt.run(
      graph({{"path", "project/sparse/0"}, {"format", "colmap-bin"}, {"images", "elsewhere"}, {"normalise", false}}));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const data::Scene got = data::read_scene(rt.output(r, "imp", "scene"));
  EXPECT_EQ(got.to_internal.scale, 1.0);
  EXPECT_EQ(got.cameras[0].t, scene.cameras[0].t.eval());
}

TEST_F(ImportNode, BadInputFailsTheNodeWithTheFile) {
  fs::remove(project / "images" / "view_2.png");
  const RunResult r = rt.run(graph({{"path", "project"}}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.nodes[0].state, NodeState::Failed);
  EXPECT_THAT(r.nodes[0].error, HasSubstr("images.bin record 3"));
  EXPECT_THAT(r.nodes[0].error, HasSubstr("view_2.png' not found"));
  const RunResult wrong = rt.run(graph({{"path", "project"}, {"format", "nerf"}}));
  EXPECT_THAT(wrong.nodes[0].error, HasSubstr("no nerf scene in"));
  const RunResult empty = rt.run(graph(json::object()));
  EXPECT_THAT(empty.nodes[0].error, HasSubstr("param 'path' is empty"));
}

TEST_F(ImportNode, EveryParamIsDocumented) {
  const NodeType* t = rt.registry().find("ibr.scene.import");
  ASSERT_NE(t, nullptr);
  EXPECT_FALSE(t->doc.empty());
  for (const auto& p : t->params) EXPECT_FALSE(p.doc.empty()) << p.name;
  for (const auto& p : t->outputs) EXPECT_FALSE(p.doc.empty()) << p.name;
}

TEST_F(ImportNode, ProgressAndCancelPerImage) {
  std::vector<double> fractions;
  int checks = 0;
  ImportOptions o;
  o.progress = [&](double f, const std::string&) { fractions.push_back(f); };
  o.check_cancel = [&] {
    if (++checks == 3) throw Cancelled();
  };
  EXPECT_THROW(import_scene(project, o), Cancelled);
  EXPECT_EQ(fractions, (std::vector<double>{0.25, 0.5}));  // two of four images, then stopped
}
