// ibr.eval.objects through the registry, executor and cache, on artifacts
// written by test.objects_source from the constructed street.
#include "ibrflow/eval_objects/nodes.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/preprocess_source.h"  // expect_documented
#include "ibrflow_test/runtime.h"
#include "objects_fixture.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

// Two cars in three views, detected perfectly; car 1 posed 7 deg off about Z.
NodeType objects_source() {
  return NodeTypeBuilder("test.objects_source", 1)
      .doc("a constructed street: truth with two cars, their detections, poses, a database and photos")
      .output("truth", DataType::DepthMaps, "truth with objects")
      .output("detections", DataType::Detections, "one box per shown car")
      .output("poses", DataType::ObjectPoses, "the sedan and the van, car 1 turned by 7 deg")
      .output("database", DataType::ModelDatabase, "sedan and van")
      .output("scene", DataType::Scene, "the photos")
      .param_bool("detect", true, "write the boxes; false: none")
      .run([](NodeContext& ctx) {
        std::vector<test::StreetCar> cars(2);
        cars[0].model_to_world = test::pose({-5, 0, 0});
        cars[1].id = 2, cars[1].name = "van", cars[1].dims = {5, 2, 2},
        cars[1].model_to_world = test::pose({0, 1, 0}, 90);
        const data::TruthObjects t = test::street_truth(cars, 3);
        test::write_truth(ctx.output("truth"), t, 3);
        data::Detections d = test::perfect_detections(t, 3);
        if (!ctx.param<bool>("detect"))
          for (auto& v : d.views) v.boxes.clear();
        data::write_detections(ctx.output("detections"), d);
        data::ObjectPoses p;
        for (int i = 0; i < 2; ++i) {
          data::ObjectPose o;
          o.object = 101 + i;
          o.ranked = {{i, cars[static_cast<std::size_t>(i)].name, 0.9}};
          o.views = {{"view_1", 0, 0, 0, 0.9}};
          o.posed = true, o.model = i, o.name = o.ranked[0].name;
          o.model_to_world = cars[static_cast<std::size_t>(i)].model_to_world;
          p.objects.push_back(o);
        }
        p.objects[0].model_to_world = test::pose({-5, 0, 0}, 7);
        data::write_object_poses(ctx.output("poses"), p);
        test::write_database(ctx.output("database"), {{"sedan", {4.0, 1.8, 1.5}}, {"van", {5, 2, 2}}});
        test::write_street_scene(ctx.output("scene"), t, 3);
      })
      .build();
}

class EvalObjectsNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_eval_objects_nodes(rt.registry());
    rt.registry().add(objects_source(), "test");
  }
  Graph graph(bool optional_inputs, json source = json::object()) {
    Graph g;
    g.id = "objects";
    g.base_dir = rt.dir();
    g.nodes.push_back(node("src", "test.objects_source", std::move(source)));
    g.nodes.push_back(node("eval", "ibr.eval.objects"));
    g.links.push_back(link("src.truth -> eval.truth"));
    g.links.push_back(link("src.detections -> eval.detections"));
    if (optional_inputs)
      for (const char* p : {"poses", "database", "scene"})
        g.links.push_back(link(std::string("src.") + p + " -> eval." + p));
    return g;
  }
  test::Runtime rt;
};

}  // namespace

TEST_F(EvalObjectsNode, ParamsAreDocumentedAndTheStructsDefaults) {
  test::expect_struct_defaults(rt.registry(), "ibr.eval.objects", eval_objects::objects_params());
  test::expect_documented(*rt.registry().find("ibr.eval.objects"));
}

TEST_F(EvalObjectsNode, ScoresTheChainAndWritesACropPerCar) {
  const RunResult r = rt.run(graph(true));
  ASSERT_TRUE(r.ok()) << r.find("eval")->error;
  const Artifact a = rt.output(r, "eval", "metrics");
  const data::Metrics m = data::read_metrics(a);
  EXPECT_DOUBLE_EQ(*m.get("objects.detection_ap50"), 1.0);
  EXPECT_DOUBLE_EQ(*m.get("objects.detection_precision"), 1.0);
  EXPECT_DOUBLE_EQ(*m.get("objects.detection_recall"), 1.0);
  EXPECT_DOUBLE_EQ(*m.get("objects.cars"), 2);
  EXPECT_DOUBLE_EQ(*m.get("objects.found"), 2);
  EXPECT_DOUBLE_EQ(*m.get("objects.retrieval_top1"), 1.0);
  EXPECT_NEAR(*m.get("objects.rotation_error_deg_mean"), 3.5, 1e-6);
  EXPECT_GT(*m.get("objects.posed_box_iou_mean"), 0.8);
  // detections and poses come from one node: its time counted once.
  ASSERT_TRUE(m.get("objects.seconds").has_value());
  const data::MetricsTable* timing = m.find_table("objects_timing");
  ASSERT_NE(timing, nullptr);
  ASSERT_EQ(timing->rows.size(), 1u);
  EXPECT_EQ(timing->rows[0][0], "src");
  EXPECT_DOUBLE_EQ(timing->rows[0][2].get<double>(), *m.get("objects.seconds"));
  // Every key in the meta summary, the undefined ones null.
  const json& s = a.meta().at("objects");
  for (const auto& k : eval_objects::metric_keys()) EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_TRUE(s.at("retrieval_dims_error_pct").is_null());
  EXPECT_TRUE(s.at("inferred_precision").is_null());
  const data::MetricsTable* cars = m.find_table("objects_per_car");
  ASSERT_NE(cars, nullptr);
  ASSERT_EQ(cars->rows.size(), 2u);
  for (int car : {1, 2}) {
    const std::string rel = "objects/car_" + std::to_string(car) + ".png";
    ASSERT_TRUE(a.has_file(rel)) << rel;
    const cv::Mat crop = cv::imread(a.file(rel).string(), cv::IMREAD_COLOR);
    EXPECT_EQ(crop.rows, 128);
    EXPECT_GT(crop.cols, 3 * 16);
    EXPECT_EQ(cars->rows[static_cast<std::size_t>(car - 1)].back(), rel);
  }
  ASSERT_NE(m.find_table("objects_per_view"), nullptr);
  EXPECT_EQ(m.find_table("objects_per_view")->rows.size(), 3u);
}

TEST_F(EvalObjectsNode, WithoutOptionalInputsOrDetections) {
  const RunResult r = rt.run(graph(false, {{"detect", false}}));
  ASSERT_TRUE(r.ok()) << r.find("eval")->error;
  const Artifact a = rt.output(r, "eval", "metrics");
  const data::Metrics m = data::read_metrics(a);
  EXPECT_DOUBLE_EQ(*m.get("objects.detection_ap50"), 0.0);
  EXPECT_DOUBLE_EQ(*m.get("objects.detection_recall"), 0.0);
  EXPECT_FALSE(m.get("objects.detection_precision").has_value());
  EXPECT_DOUBLE_EQ(*m.get("objects.found"), 0);
  EXPECT_FALSE(m.get("objects.retrieval_top1").has_value());
  EXPECT_FALSE(a.meta().at("notes").empty());
  EXPECT_FALSE(a.has_file("objects/car_1.png"));
}
