// ibr.detect.dnn through the executor: the network from params or from a
// linked model of kind "dnn", a model of another kind refused by name, the
// detections artifact and its timing, and the descriptor's defaults.
#include "expect_box.h"
#include "tiny_darknet.h"

#include "ibrflow/detect_dnn/nodes.h"

#include "ibrflow_test/error_of.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/scene_source.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::blue;
using test::patch_image;
using test::red;

namespace {

// View 0: a car in cell (1, 2) and a person in cell (3, 0); view 1: nothing.
std::pair<data::Scene, std::vector<cv::Mat>> two_views() {
  data::Scene s;
  for (int i = 0; i < 2; ++i) {
    data::Camera c;
    c.name = "v" + std::to_string(i);
    c.width = c.height = 32;
    c.fx = c.fy = 30;
    c.cx = c.cy = 16;
    c.t = Eigen::Vector3d(-0.1 * i, 0, 0);
    s.cameras.push_back(c);
  }
  return {s, {patch_image({32, 32}, {{{10, 18, 4, 4}, red()}, {{26, 2, 4, 4}, blue()}}), patch_image({32, 32}, {})}};
}

class DnnNode : public ::testing::Test {
 protected:
  void SetUp() override {
    register_detect_dnn_nodes(rt_.registry());
    test::register_scene_source(rt_.registry(), "test.scene", two_views);
    net_ = test::write_tiny_darknet(rt_.dir() / "net");
  }
  // A source node writing a trained_model: the tiny network as kind "dnn"
  // when `j` is null, else a model.json of `j` alone.
  void register_model(json j = nullptr) {
    rt_.registry().add(NodeTypeBuilder("test.model", 1)
                           .output("model", DataType::TrainedModel, "a model")
                           .run([this, j](NodeContext& ctx) {
                             ArtifactWriter& out = ctx.output("model");
                             if (j.is_null()) {
                               detect_dnn::NetworkFiles f;
                               f.weights = net_.weights;
                               f.config = net_.cfg;
                               f.classes = net_.classes;
                               f.input_width = f.input_height = 32;
                               detect_dnn::write_dnn_model(out, f);
                             } else {
                               out.write_json("model.json", j);
                             }
                           })
                           .build());
  }
  json net_params() const {
    return {{"weights", net_.weights.string()},
            {"config", net_.cfg.string()},
            {"classes", net_.classes.string()},
            {"input_width", 32},
            {"input_height", 32}};
  }
  Graph graph(json params, bool with_model = false) {
    Graph g;
    g.id = "dnn";
    g.nodes = {test::node("scene", "test.scene"), test::node("det", "ibr.detect.dnn", std::move(params))};
    g.links = {test::link("scene.scene -> det.scene")};
    if (with_model) {
      g.nodes.push_back(test::node("model", "test.model"));
      g.links.push_back(test::link("model.model -> det.model"));
    }
    return g;
  }
  std::string node_error(const Graph& g) {
    const RunResult r = rt_.run(g);
    EXPECT_FALSE(r.ok());
    const NodeStats* s = r.find("det");
    return s ? s->error : std::string();
  }

  test::Runtime rt_;
  test::TinyNet net_;
};

}  // namespace

TEST_F(DnnNode, FindsTheCarsOfEveryViewFromParams) {
  const Graph g = graph(net_params());
  const RunResult r = rt_.run(g);
  ASSERT_TRUE(r.ok()) << r.to_json(g).dump(2);
  const data::Detections d = data::read_detections(rt_.output(r, "det", "detections"));
  EXPECT_EQ(d.detector, "ibr.detect.dnn");
  ASSERT_EQ(d.views.size(), 2u);
  EXPECT_EQ(d.views[0].view, "v0");
  ASSERT_EQ(d.views[0].boxes.size(), 1u);  // keep_classes "car" drops the person
  const data::Detection& car = d.views[0].boxes[0];
  test::expect_box(car, {4, 20, 16, 24}, "car");
  EXPECT_NEAR(car.score, test::tiny_score(255), 1e-3);
  EXPECT_TRUE(d.views[1].boxes.empty());
  EXPECT_EQ(d.info.at("seconds_per_view").size(), 2u);
  EXPECT_GT(d.info.at("seconds_per_megapixel").get<double>(), 0.0);
  EXPECT_EQ(d.info.at("format"), "darknet");
  EXPECT_EQ(d.info.at("network"), "tiny.weights");  // no absolute path in reports
  EXPECT_EQ(d.info.at("kept_classes"), json::array({"car"}));
}

TEST_F(DnnNode, LinkedDnnModelReplacesTheParams) {
  register_model();
  // No network params, default 416 input: the model names files and size.
  const Graph g = graph({{"keep_classes", "person"}}, true);
  const RunResult r = rt_.run(g);
  ASSERT_TRUE(r.ok()) << r.to_json(g).dump(2);
  const data::Detections d = data::read_detections(rt_.output(r, "det", "detections"));
  ASSERT_EQ(d.views[0].boxes.size(), 1u);
  EXPECT_EQ(d.views[0].boxes[0].cls, "person");
  EXPECT_TRUE(d.views[0].boxes[0].truncated);
  EXPECT_EQ(d.info.at("input"), json::array({32, 32}));
}

TEST_F(DnnNode, ModelOfAnotherKindIsRefusedByName) {
  register_model({{"kind", "hog-svm-components"}, {"components", json::array()}});
  const std::string e = node_error(graph(net_params(), true));
  EXPECT_NE(e.find("kind is 'hog-svm-components'"), std::string::npos) << e;
  EXPECT_NE(e.find("ibr.detect.cars"), std::string::npos) << e;
}

TEST_F(DnnNode, ModelNamingAFileItLacksIsRefused) {
  register_model({{"kind", "dnn"}, {"weights", "gone.weights"}});
  const std::string e = node_error(graph(net_params(), true));
  EXPECT_NE(e.find("'weights' names 'gone.weights', which the artifact does not hold"), std::string::npos) << e;
}

TEST_F(DnnNode, MissingOrEmptyWeightsAreNamed) {
  json p = net_params();
  p["weights"] = (rt_.dir() / "nope.weights").string();
  // Input files are hashed into the cache key, so the graph fails first.
  const std::string e = test::error_of<GraphInvalid>([&] { rt_.run(graph(p)); });
  EXPECT_NE(e.find("param 'weights'"), std::string::npos) << e;
  p.erase("weights");
  const std::string empty = node_error(graph(p));
  EXPECT_NE(empty.find("param 'weights' is empty"), std::string::npos) << empty;
}

TEST_F(DnnNode, TruncatedWeightsFailTheNodeNotTheProcess) {
  std::filesystem::resize_file(net_.weights, std::filesystem::file_size(net_.weights) - 4);
  const std::string e = node_error(graph(net_params()));
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

// Params named once: the descriptor's defaults are DnnOptions{}'s.
TEST_F(DnnNode, DescriptorDefaultsAreTheOptionsStruct) {
  test::expect_struct_defaults(rt_.registry(), "ibr.detect.dnn", detect_dnn::param_table());
}
