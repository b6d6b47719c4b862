// Points at 1e6 scene units: the world moved by a million units, written as
// a COLMAP model and imported (the import normalises), renders like the
// same world at the origin.
#include "chain.h"

#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/nodes.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

using namespace ibrflow;
using namespace ibrflow::extremes;

namespace {

const Eigen::Vector3d kFar(1e6, -1e6, 1e6);

WorldSpec world(bool far) {
  WorldSpec w;
  if (far) w.offset = kFar;
  return w;
}

// The COLMAP project folder (sparse/ + images/) of the world.
void write_project(const WorldSpec& w, const fs::path& dir) {
  Built b = build(w);
  fs::create_directories(dir / "images");
  for (std::size_t i = 0; i < b.scene.cameras.size(); ++i) {
    auto& c = b.scene.cameras[i];
    c.name = c.image = c.name + ".png";
    ASSERT_TRUE(cv::imwrite((dir / "images" / c.name).string(), b.images[i]));
  }
  scene_import::export_colmap_binary(b.scene, dir / "sparse");
}

// "test.novel_for": the world's novel cameras, taken into the imported
// scene's internal frame by its to_internal.
NodeType novel_node() {
  return NodeTypeBuilder("test.novel_for", 1)
      .doc("novel cameras of the world in the frame of an imported scene")
      .input("scene", DataType::Scene, "the imported scene")
      .output("novel", DataType::Scene, "novel cameras with their true images")
      .param_bool("far", false, "the world moved by 1e6")
      .run([](NodeContext& ctx) {
        const data::Scene imported = data::read_scene(ctx.input("scene"));
        Built b = build(world(ctx.param<bool>("far")));
        data::transform_scene(b.novel, imported.to_internal);
        data::write_scene(ctx.output("novel"), b.novel, b.novel_images);
      })
      .build();
}

struct Outcome {
  std::map<std::string, data::RendersInfo> renders;
  std::map<std::string, double> coverage;
  data::Scene scene;
};

Outcome run_imported(bool far) {
  test::Runtime rt;
  register_chain(rt.registry());
  register_scene_import_nodes(rt.registry());
  rt.registry().add(novel_node(), "test");
  write_project(world(far), rt.dir() / "project");
  Graph g;
  g.id = "import";
  g.base_dir = rt.dir();
  g.nodes = {test::node("import", "ibr.scene.import", {{"path", (rt.dir() / "project").string()}}),
             test::node("nov", "test.novel_for", {{"far", far}})};
  g.links = {test::link("import.scene -> nov.scene")};
  add_chain(g, "import.scene", "nov.novel");
  const RunResult r = rt.run(g);
  EXPECT_TRUE(r.ok()) << failures(r);
  Outcome o;
  o.coverage = expect_finite_chain(rt, r, "nov");
  o.scene = data::read_scene(rt.output(r, "import", "scene"));
  for (const std::string& m : kRenderers) o.renders[m] = data::read_renders(rt.output(r, m, "renders"));
  return o;
}

TEST(FarCoordinates, SceneAMillionUnitsAwayRendersLikeAtTheOrigin) {
  const Outcome near = run_imported(false), far = run_imported(true);
  // Normalisation brings both to the same internal frame.
  ASSERT_EQ(near.scene.cameras.size(), far.scene.cameras.size());
  for (std::size_t i = 0; i < near.scene.cameras.size(); ++i)
    EXPECT_LT((near.scene.cameras[i].centre() - far.scene.cameras[i].centre()).norm(), 1e-6) << i;
  EXPECT_LT((far.scene.to_internal.invert(Eigen::Vector3d::Zero()) - kFar).norm(), 1.0);
  for (const std::string& m : kRenderers) {
    EXPECT_GT(far.coverage.at(m), 0.9) << m;
    EXPECT_NEAR(far.coverage.at(m), near.coverage.at(m), 0.01) << m;
    const auto& a = near.renders.at(m).frames.at(0).image;
    const auto& b = far.renders.at(m).frames.at(0).image;
    ASSERT_EQ(a.size(), b.size()) << m;
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    EXPECT_LT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 3.0) << m;  // grey levels
  }
}

}  // namespace
