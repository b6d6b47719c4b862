// ibr.scene.synthetic through the executor, its split and its limits.
#include "fixture.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/scene_synthetic/model.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <set>

using namespace ibrflow;
using namespace ibrflow::scene_synthetic;

namespace {

Graph one_node(const fs::path& dir, json params) {
  Graph g;
  g.id = "synthetic";
  g.base_dir = dir;
  g.nodes.push_back(ibrflow::test::node("street", "ibr.scene.synthetic", std::move(params)));
  return g;
}

}  // namespace

TEST(Node, EveryParamIsDocumentedWithRangeAndUnit) {
  Registry reg;
  register_scene_synthetic_nodes(reg);
  const NodeType* t = reg.find("ibr.scene.synthetic");
  ASSERT_NE(t, nullptr);
  EXPECT_FALSE(t->doc.empty());
  for (const auto& p : t->params) {
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Float) {
      EXPECT_TRUE(p.min && p.max) << p.name;
      EXPECT_TRUE(p.name == "seed" || !p.unit.empty()) << p.name;
    }
  }
  for (const auto& o : t->outputs) EXPECT_FALSE(o.doc.empty()) << o.name;
  // Params named once: the descriptor's defaults are the structs' own.
  const json d = t->default_params();
  const scene_synthetic::StreetSpec street;
  const scene_synthetic::MvsParams mvs;
  EXPECT_EQ(d.at("views"), street.views);
  EXPECT_EQ(d.at("heldout_every"), street.heldout_every);
  EXPECT_EQ(d.at("width"), street.width);
  EXPECT_EQ(d.at("height"), street.height);
  EXPECT_EQ(d.at("seed"), street.seed);
  EXPECT_EQ(d.at("mvs_ncc_threshold"), mvs.ncc_threshold);
  EXPECT_EQ(d.at("mvs_noise"), mvs.noise);
  EXPECT_EQ(d.at("mvs_outliers"), mvs.outlier_fraction);
  EXPECT_EQ(d.at("mvs_samples"), mvs.sample_density);
  EXPECT_EQ(d.at("mvs_min_views"), mvs.min_views);
  EXPECT_EQ(d.at("mesh"), true);
}

TEST(Node, RunsThroughTheExecutorAndItsOutputsReadBack) {
  ibrflow::test::Runtime rt;
  register_scene_synthetic_nodes(rt.registry());
  const Graph g = one_node(rt.dir(), {{"views", 10}, {"heldout_every", 4}, {"width", 96}, {"height", 72}, {"seed", 3}});
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;

  const Artifact sa = rt.output(r, "street", "scene");
  const data::Scene scene = data::read_scene(sa);
  EXPECT_EQ(scene.format, "synthetic");
  EXPECT_EQ(scene.cameras.size(), 8u);  // views 2 and 6 are held out
  EXPECT_FALSE(scene.points.empty());
  ASSERT_TRUE(scene.mesh.has_value());
  EXPECT_GT(scene.mesh->faces.size(), 1000u);
  for (const auto& c : scene.cameras) EXPECT_EQ(data::read_scene_image(sa, c).size(), cv::Size(96, 72));
  const data::NpyArray labels = data::read_npy(sa.file("mvs_points.npy"));
  EXPECT_EQ(labels.shape, (std::vector<std::size_t>{scene.points.size(), 3}));
  const data::NpyArray fm = data::read_npy(sa.file("mesh_materials.npy"));
  EXPECT_EQ(fm.count(), scene.mesh->faces.size());
  EXPECT_TRUE(sa.meta().contains("mvs"));

  const Artifact ha = rt.output(r, "street", "heldout");
  const data::Scene held = data::read_scene(ha);
  ASSERT_EQ(held.cameras.size(), 2u);
  EXPECT_TRUE(held.points.empty());
  EXPECT_EQ(held.cameras[0].name, "view_02");
  EXPECT_EQ(held.cameras[1].name, "view_06");

  const data::Truth all = data::read_truth(rt.output(r, "street", "truth"));
  // The writer's material table must reach readers that cannot link this library.
  ASSERT_EQ(all.materials.size(), static_cast<std::size_t>(kMaterialCount));
  for (const auto& [id, name] : all.materials) EXPECT_EQ(name, material_name(id)) << id;
  const std::vector<data::TruthView>& truth = all.views;
  ASSERT_EQ(truth.size(), 10u);
  for (const auto& t : truth) {
    const data::Scene& s = t.split == "heldout" ? held : scene;
    ASSERT_LT(static_cast<std::size_t>(t.split_index), s.cameras.size());
    const data::Camera& c = s.cameras[static_cast<std::size_t>(t.split_index)];
    EXPECT_EQ(c.name, t.name);
    EXPECT_TRUE(c.R.isApprox(t.camera.R) && c.t.isApprox(t.camera.t)) << t.name;
    EXPECT_EQ(t.depth.size(), cv::Size(96, 72));
    EXPECT_GT(cv::countNonZero(t.depth), 96 * 72 / 2);
    EXPECT_EQ(t.split, (t.index == 2 || t.index == 6) ? "heldout" : "train");
  }
  // Same params: a cache hit.
  EXPECT_TRUE(rt.run(g).nodes[0].cache_hit);
}

TEST(Node, HeldOutViewsAreNotInTheTrainingScene) {
  for (int views : {10, 16, 30})
    for (int k : {2, 3, 8, 30}) {
      StreetSpec s = fixture::small_spec();
      s.views = views;
      s.heldout_every = k;
      int held = 0;
      for (const auto& v : street_path(s)) {
        EXPECT_EQ(v.heldout, v.index % k == std::min(k / 2, (views - 1) / 2));
        held += v.heldout;
      }
      EXPECT_GE(held, 1) << views << " views, every " << k;
      EXPECT_LE(held, (views + 1) / 2);
    }
  // heldout_distance backs the held-out cameras away along their view ray to
  // k times their distance from the facade point they look at (y = 9); the
  // training cameras stay where they were.
  StreetSpec near = fixture::small_spec(), far = near;
  far.heldout_distance = 2.0;
  const auto pn = street_path(near), pf = street_path(far);
  ASSERT_EQ(pn.size(), pf.size());
  for (std::size_t i = 0; i < pn.size(); ++i) {
    const data::Camera &a = pn[i].camera, &b = pf[i].camera;
    EXPECT_TRUE(a.R.isApprox(b.R)) << a.name;
    const Eigen::Vector3d fwd = a.R.row(2).transpose(), C = a.centre();
    const double to_facade = (9.0 - C.y()) / fwd.y();
    const Eigen::Vector3d want = pn[i].heldout ? Eigen::Vector3d(C - to_facade * fwd) : C;
    EXPECT_LT((b.centre() - want).norm(), 1e-9) << a.name;
  }
  for (double bad : {0.5, kMaxHeldoutDistance + 1}) {
    far.heldout_distance = bad;
    try {
      street_path(far);
      ADD_FAILURE() << bad << " accepted";
    } catch (const NodeError& e) {
      EXPECT_NE(std::string(e.what()).find("heldout_distance"), std::string::npos) << e.what();
    }
  }
  const Generated& g = fixture::small_scene();
  std::set<std::string> train;
  for (const auto& c : g.train.cameras) train.insert(c.name);
  ASSERT_FALSE(g.heldout.cameras.empty());
  for (const auto& c : g.heldout.cameras) {
    EXPECT_EQ(train.count(c.name), 0u) << c.name;
    for (const auto& t : g.train.cameras) EXPECT_GT((t.centre() - c.centre()).norm(), 0.1);
  }
  EXPECT_EQ(g.train.cameras.size() + g.heldout.cameras.size(), g.path.size());
  EXPECT_TRUE(g.heldout.points.empty());
}

TEST(Node, ParameterExtremesWorkOrFailClearly) {
  for (int views : {10, 30}) {
    StreetSpec s = fixture::small_spec();
    s.views = views;
    s.width = 32;
    s.height = 24;
    const Generated g = generate(s, fixture::small_mvs(), false);
    EXPECT_EQ(g.renders.size(), static_cast<std::size_t>(views));
    EXPECT_FALSE(g.train.mesh.has_value());
  }
  StreetSpec tiny = fixture::small_spec();
  tiny.width = 16;
  tiny.height = 16;
  const Generated g = generate(tiny, fixture::small_mvs(), true);
  EXPECT_EQ(g.renders[0].rgb.size(), cv::Size(16, 16));
  EXPECT_GT(cv::countNonZero(g.renders[0].depth), 0);

  auto message = [](StreetSpec s) -> std::string {
    try {
      check_street_spec(s);
    } catch (const NodeError& e) {
      return e.what();
    }
    return "";
  };
  StreetSpec s = fixture::small_spec();
  s.views = 9;
  EXPECT_NE(message(s).find("'views' = 9"), std::string::npos) << message(s);
  s = fixture::small_spec();
  s.width = 15;
  EXPECT_NE(message(s).find("'width' = 15"), std::string::npos) << message(s);
  s = fixture::small_spec();
  s.views = 30;
  s.width = s.height = 4096;
  EXPECT_NE(message(s).find("MPixel"), std::string::npos) << message(s);

  // Through the executor, an out-of-range param is refused before running.
  ibrflow::test::Runtime rt;
  register_scene_synthetic_nodes(rt.registry());
  try {
    rt.run(one_node(rt.dir(), {{"views", 31}}));
    FAIL() << "expected a validation error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'views' = 31"), std::string::npos) << e.what();
  }
}
