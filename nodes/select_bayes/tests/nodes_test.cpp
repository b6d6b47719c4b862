// ibr.select.bayes through the real registry, executor and cache: on the
// constructed planes of plane_scene.h, and at the end of the synthetic
// preprocessing chain with ground-truth materials.
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/select_bayes/nodes.h"
#include "ibrflow/select_bayes/report.h"
#include "ibrflow/scene_synthetic/nodes.h"

#include "ibrflow/executor.h"
#include "ibrflow/cache.h"
#include "ibrflow/fsutil.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/temp_dir.h"
#include "plane_scene.h"
#include "ibrflow_test/preprocess_source.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <iostream>

using namespace ibrflow;
using ibrflow::test::link;
using ibrflow::test::node;

namespace {

// The four views of a slanted textured plane as artifacts; "rename_planes"
// misnames the planes' second view.
NodeType plane_source_node() {
  return NodeTypeBuilder("test.plane_source", 1)
      .doc("constructed scene, superpixels, depth samples and planes of a textured plane")
      .output("scene", DataType::Scene, "four cameras in a row")
      .output("superpixels", DataType::Superpixels, "12 px grids")
      .output("depth_samples", DataType::DepthSamples, "exact samples")
      .output("planes", DataType::Planes, "exact planes")
      .param_bool("rename_planes", false, "misname the second planes view")
      .run([](NodeContext& ctx) {
        const auto in = select_bayes::test::make_views({0.0, 0.3, 0.6, 0.9}, select_bayes::test::slanted(40));
        data::Scene scene;
        scene.format = "synthetic";
        std::vector<cv::Mat> images;
        data::SuperpixelWriter sw(ctx.output("superpixels"));
        std::vector<data::DepthSampleView> samples;
        std::vector<data::PlaneView> planes;
        for (const auto& v : in) {
          scene.cameras.push_back(v.camera);
          images.push_back(v.image);
          sw.add(v.segmentation);
          samples.push_back(v.samples);
          planes.push_back(v.planes);
        }
        if (ctx.param<bool>("rename_planes")) planes[1].name = "elsewhere";
        data::write_scene(ctx.output("scene"), scene, images);
        sw.finish();
        data::write_depth_samples(ctx.output("depth_samples"), samples);
        data::write_planes(ctx.output("planes"), planes);
      })
      .build();
}

class BayesNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_scene_synthetic_nodes(rt.registry());
    register_segment_slic_nodes(rt.registry());
    register_depth_samples_nodes(rt.registry());
    register_depth_synthesis_nodes(rt.registry());
    register_planes_nodes(rt.registry());
    register_select_bayes_nodes(rt.registry());
    rt.registry().add(plane_source_node(), "test");
  }

  Graph constructed(json source_params = json::object()) {
    Graph g;
    g.id = "bayes";
    g.base_dir = rt.dir();
    g.nodes = {node("src", "test.plane_source", std::move(source_params)), node("bayes", "ibr.select.bayes")};
    for (const char* l : {"src.scene -> bayes.scene", "src.superpixels -> bayes.superpixels",
                          "src.depth_samples -> bayes.depth_samples", "src.planes -> bayes.planes"})
      g.links.push_back(link(l));
    return g;
  }

  // synthetic street -> SLIC -> samples -> synthesis -> planes -> labels (+ truth)
  Graph chain(bool truth) {
    Graph g;
    g.id = "chain";
    g.base_dir = rt.dir();
    g.nodes = {node("street", "ibr.scene.synthetic",
                    {{"views", 12}, {"heldout_every", 2}, {"width", 128}, {"height", 96}, {"seed", 1}}),
               node("slic", "ibr.segment.slic", {{"count", 120}}),
               node("samples", "ibr.depth.samples", {{"use_mesh", false}}),
               node("synthesis", "ibr.depth.synthesis"),
               node("planes", "ibr.geometry.planes"),
               node("bayes", "ibr.select.bayes")};
    for (const char* l :
         {"street.scene -> slic.scene", "street.scene -> samples.scene", "slic.superpixels -> samples.superpixels",
          "street.scene -> synthesis.scene", "slic.superpixels -> synthesis.superpixels",
          "samples.depth_samples -> synthesis.depth_samples", "street.scene -> planes.scene",
          "slic.superpixels -> planes.superpixels", "synthesis.depth_samples -> planes.depth_samples",
          "street.scene -> bayes.scene", "slic.superpixels -> bayes.superpixels",
          "synthesis.depth_samples -> bayes.depth_samples", "planes.planes -> bayes.planes"})
      g.links.push_back(link(l));
    if (truth) g.links.push_back(link("street.truth -> bayes.truth"));
    return g;
  }

  ibrflow::test::Runtime rt;
};

}  // namespace

TEST_F(BayesNode, EveryParamIsDocumentedAndMatchesTheDefaults) {
  const NodeType* t = rt.registry().find("ibr.select.bayes");
  ASSERT_NE(t, nullptr);
  ibrflow::test::expect_documented(*t);
  EXPECT_EQ(select_bayes::param_table().write(select_bayes::BayesParams{}), t->default_params());
  const ParamSpec* beta = t->find_param("beta_alpha1");
  ASSERT_NE(beta, nullptr);
  EXPECT_FALSE(param_enabled(*beta, t->default_params()));  // uniform prior: the shapes do nothing
  json with_beta = t->default_params();
  with_beta["prior"] = "beta";
  EXPECT_TRUE(param_enabled(*beta, with_beta));
  const auto p = select_bayes::params_from_json(t->default_params());
  const select_bayes::BayesParams d;
  EXPECT_EQ(p.neighbours, d.neighbours);
  EXPECT_EQ(p.sigma_geom, d.sigma_geom);
  EXPECT_EQ(p.sigma_photo_planar, d.sigma_photo_planar);
  EXPECT_EQ(p.sigma_photo_swarp, d.sigma_photo_swarp);
  EXPECT_EQ(p.visibility, d.visibility);
  EXPECT_EQ(p.visibility_tolerance, d.visibility_tolerance);
  EXPECT_EQ(p.min_visible, d.min_visible);
  EXPECT_EQ(p.pixel_stride, d.pixel_stride);
  EXPECT_EQ(p.min_mapped, d.min_mapped);
  EXPECT_EQ(p.prior, d.prior);
  EXPECT_EQ(p.beta.alpha1, d.beta.alpha1);
  EXPECT_EQ(p.beta.beta2, d.beta.beta2);
  EXPECT_EQ(p.solver, d.solver);
  EXPECT_EQ(p.warp.grid, d.warp.grid);
  EXPECT_EQ(p.warp.shape_weight, d.warp.shape_weight);
  EXPECT_EQ(p.warp.synthetic_weight, d.warp.synthetic_weight);
}

TEST_F(BayesNode, LabelsAConstructedSlantedPlaneAndCachesTheResult) {
  const RunResult r = rt.run(constructed());
  ASSERT_TRUE(r.ok()) << r.find("bayes")->error;
  const Artifact a = rt.output(r, "bayes", "labels");
  const auto views = data::read_labels(a);
  ASSERT_EQ(views.size(), 4u);
  int plan = 0, scored = 0;
  for (const auto& v : views)
    for (const auto& l : v.labels)
      if (l.views > 0) ++scored, plan += l.label == 1;
  EXPECT_GE(plan, scored * 9 / 10);
  const json& m = a.meta();
  ASSERT_TRUE(m.contains("proportions"));
  EXPECT_EQ(m.at("proportions").at("per_view").size(), 4u);
  EXPECT_EQ(m.at("proportions").at("counts").at("superpixels"), 4 * 48);
  EXPECT_GT(m.at("proportions").at("mean").at("PLAN").get<double>(), 50.0);
  EXPECT_TRUE(m.contains("timings_s"));
  EXPECT_FALSE(m.contains("materials"));
  EXPECT_TRUE(a.has_file("0000.png"));
  EXPECT_TRUE(rt.run(constructed()).find("bayes")->cache_hit);
}

TEST_F(BayesNode, MismatchedPlaneViewsNameTheView) {
  const RunResult r = rt.run(constructed({{"rename_planes", true}}));
  ASSERT_FALSE(r.ok());
  const std::string& e = r.find("bayes")->error;
  EXPECT_NE(e.find("elsewhere"), std::string::npos) << e;
  EXPECT_NE(e.find("cam1"), std::string::npos) << e;
}

TEST_F(BayesNode, BadParamValuesAreRefused) {
  Graph g = constructed();
  g.nodes[1].params["beta_alpha1"] = 0.5;  // below the declared range: refused before running
  try {
    rt.run(g);
    FAIL() << "expected GraphInvalid";
  } catch (const GraphInvalid& e) {
    EXPECT_NE(std::string(e.what()).find("beta_alpha1"), std::string::npos) << e.what();
  }
  // Values the declared ranges cannot express are checked by the node itself.
  json p = rt.registry().find("ibr.select.bayes")->default_params();
  p["sigma_photo_swarp"] = 0.0;
  EXPECT_THROW(select_bayes::params_from_json(p), NodeError);
  p = rt.registry().find("ibr.select.bayes")->default_params();
  p["solver"] = "gauss";
  EXPECT_THROW(select_bayes::params_from_json(p), NodeError);
  // A grid the warp refuses is refused by validation, not half-way through a run.
  Graph big = constructed();
  big.nodes[1].params["grid"] = warp::kMaxGrid + 1;
  EXPECT_THROW(rt.run(big), GraphInvalid);
}

TEST_F(BayesNode, SyntheticStreetChainGivesLabelsPerMaterial) {
  const RunResult r = rt.run(chain(true));
  ASSERT_TRUE(r.ok()) << [&] {
    std::string e;
    for (const auto& n : r.nodes) e += n.node + ": " + n.error + "\n";
    return e;
  }();
  const Artifact a = rt.output(r, "bayes", "labels");
  const auto views = data::read_labels(a);
  ASSERT_EQ(views.size(), 6u);
  long long labelled = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const json index = json::parse(read_file(a.file("labels.json")));
    const std::string png = index.at("views").at(i).at("image").get<std::string>();
    const cv::Mat img = cv::imread(a.file(png).string());
    EXPECT_EQ(img.size(), cv::Size(128, 96)) << png;
    for (const auto& l : views[i].labels) labelled += l.label >= 0;
  }
  EXPECT_GT(labelled, 0);
  const json& m = a.meta();
  const json& mats = m.at("materials");
  ASSERT_TRUE(mats.contains("facade")) << mats.dump();
  long long counted = 0;
  for (const auto& [name, row] : mats.items()) {
    counted += row.at("superpixels").get<long long>();
    const double sum = row.at("FPLAN").get<double>() + row.at("PLAN").get<double>() + row.at("SWARP").get<double>() +
                       row.at("none").get<double>();
    EXPECT_NEAR(sum, 100.0, 1e-6) << name;
  }
  EXPECT_EQ(counted, m.at("proportions").at("counts").at("superpixels").get<long long>());
  EXPECT_TRUE(a.has_file("materials.csv"));
  // The choice follows the geometry (thesis Table 3.1 and Fig. 3.9): planar
  // facades take PLAN over FPLAN, car bodies (curved, not planar) mostly
  // SWARP; every method is used and few superpixels get none. The margins
  // here are wide (facade PLAN 47 % vs FPLAN 26 %, car paint SWARP 70 %).
  const auto share = [&](const std::string& mat, const char* method) { return mats.at(mat).at(method).get<double>(); };
  EXPECT_GT(share("facade", "PLAN"), share("facade", "FPLAN") + 5.0) << mats.dump();
  for (const char* other : {"FPLAN", "PLAN", "none"})
    EXPECT_GT(share("car_paint", "SWARP"), share("car_paint", other) + 10.0) << other << " " << mats.dump();
  const json& mean = m.at("proportions").at("mean");
  for (const char* method : {"FPLAN", "PLAN", "SWARP"}) EXPECT_GT(mean.at(method).get<double>(), 5.0) << method;
  EXPECT_LT(mean.at("none").get<double>(), 5.0);
  std::cout << "proportions: " << m.at("proportions").at("mean").dump() << " +- "
            << m.at("proportions").at("std").dump() << "\nmaterials: " << mats.dump()
            << "\ncounts: " << m.at("proportions").at("counts").dump() << "\nbayes wall s: " << r.find("bayes")->wall_s
            << " timings " << m.at("timings_s").dump() << "\n";
}

// Chunks of 2 of the 6 views (each scored in its neighbours, which only
// the halo prepares) equal the whole run file for file, meta included but
// the stage times.
TEST_F(BayesNode, ChunksOfViewsEqualTheWholeRun) {
  const Graph g = chain(true);
  const RunResult whole = rt.run(g);
  ASSERT_TRUE(whole.ok()) << whole.find("bayes")->error;
  Cache cache(rt.dir() / "chunked");
  RunOptions o;
  o.chunk_size = 2;
  const RunResult split = Executor(rt.registry(), cache).run(g, o);
  ASSERT_TRUE(split.ok()) << split.find("bayes")->error;
  const Artifact a = rt.output(whole, "bayes", "labels"), b = Artifact::open(split.find("bayes")->outputs.at("labels"));
  EXPECT_EQ(a.files(), b.files());
  json ma = a.meta(), mb = b.meta();
  for (json* m : {&ma, &mb}) m->erase("producer"), m->erase("timings_s");
  EXPECT_EQ(ma, mb);
  EXPECT_EQ(b.meta().at("producer").at("chunks").at("count"), 3);
  EXPECT_TRUE(b.meta().at("timings_s").contains("merge"));

  // In one run, windows of 2 views (each preparing its neighbours, then
  // freeing them) give the same labels; the window is not in the key.
  Graph windowed = g;
  for (auto& nd : windowed.nodes)
    if (nd.id == "bayes") nd.params["window"] = 2;
  Cache wcache(rt.dir() / "windowed");
  const RunResult w = Executor(rt.registry(), wcache).run(windowed, RunOptions{});
  ASSERT_TRUE(w.ok()) << w.find("bayes")->error;
  EXPECT_EQ(w.find("bayes")->key, whole.find("bayes")->key);
  EXPECT_EQ(Artifact::open(w.find("bayes")->outputs.at("labels")).files(), a.files());
}

TEST_F(BayesNode, TruthWithoutTheViewNamesIt) {
  // The truth of a different street path: its view names are the same, but its
  // images are smaller, which the node must refuse by name.
  Graph g = chain(true);
  g.nodes.push_back(node("other", "ibr.scene.synthetic",
                         {{"views", 12}, {"heldout_every", 2}, {"width", 64}, {"height", 48}, {"seed", 1}}));
  g.links.back() = link("other.truth -> bayes.truth");
  const RunResult r = rt.run(g);
  ASSERT_FALSE(r.ok());
  const std::string& e = r.find("bayes")->error;
  EXPECT_NE(e.find("view_"), std::string::npos) << e;
  EXPECT_NE(e.find("truth"), std::string::npos) << e;
}

TEST(MaterialTruth, BrokenTruthIsAnErrorNamingInputTruthTheFileAndTheView) {
  ibrflow::test::TempDir t;
  data::Camera cam;
  cam.name = "view_00", cam.width = 8, cam.height = 6;
  const json index = {
      {"ibrflow_depth", 1},
      {"materials", json::array({{{"id", 0}, {"name", "none"}}})},
      {"views",
       json::array(
           {{{"name", "view_00"},
             {"split", "train"},
             {"index", 0},
             {"split_index", 0},
             {"files", {{"depth", "0000.depth.npy"}, {"normal", "0000.normal.npy"}, {"material", "0000.material.png"}}},
             {"camera", data::camera_to_json(cam)}}})}};
  // depth.json lists a material map the artifact does not hold.
  ArtifactWriter broken(t / "broken", DataType::DepthMaps);
  broken.write_json("depth.json", index);
  const Artifact a = broken.finish();
  try {
    select_bayes::read_material_truth(a);
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("input 'truth'"), std::string::npos) << m;
    EXPECT_NE(m.find("0000.material.png"), std::string::npos) << m;
    EXPECT_NE(m.find("view 'view_00'"), std::string::npos) << m;
  }
  // Only the material maps are read: the absent float arrays do not matter.
  ArtifactWriter good(t / "good", DataType::DepthMaps);
  good.write_json("depth.json", index);
  ASSERT_TRUE(cv::imwrite(good.path("0000.material.png").string(), cv::Mat(6, 8, CV_8U, cv::Scalar(0))));
  const select_bayes::MaterialTruth mt = select_bayes::read_material_truth(good.finish());
  EXPECT_EQ(mt.names.at(0), "none");
  ASSERT_EQ(mt.by_view.count("view_00"), 1u);
  EXPECT_EQ(mt.by_view.at("view_00").size(), cv::Size(8, 6));
}
