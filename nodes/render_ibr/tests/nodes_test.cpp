// The ibr.render.* nodes through the real executor on a tiny synthetic chain:
// ibr.scene.synthetic -> slic -> depth samples -> synthesis -> planes -> render.
#include "ibrflow/data/labels.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/render_ibr/node_params.h"

#include "ibrflow_test/preprocess_source.h"
#include "render_chain.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

const char* const kTypes[] = {"ibr.render.fplan", "ibr.render.plan", "ibr.render.swarp", "ibr.render.selective",
                              "ibr.render.ulr"};

class RenderNodes : public ::testing::Test {
 protected:
  void SetUp() override { test::register_render_chain(rt.registry()); }

  Graph chain(const std::string& type, json params) {
    Graph g = test::render_chain(rt.dir());
    test::add_renderer(g, "render", type, std::move(params), "heldout");
    return g;
  }

  test::Runtime rt;
};

}  // namespace

TEST_F(RenderNodes, EveryParamIsDocumented) {
  for (const char* id : kTypes) {
    const NodeType* t = rt.registry().find(id);
    ASSERT_NE(t, nullptr) << id;
    test::expect_documented(*t);
    EXPECT_EQ(t->version, 3);
    EXPECT_TRUE(t->timed && t->exclusive) << id;
    EXPECT_EQ(t->resources.gpus, 1) << id << ": a cluster job of a renderer asks for a GPU";
    EXPECT_EQ(t->find_input("labels") != nullptr, std::string(id) == "ibr.render.selective") << id;
    EXPECT_EQ(t->find_param("solver") != nullptr,
              std::string(id) == "ibr.render.swarp" || std::string(id) == "ibr.render.selective");
  }
  EXPECT_EQ(rt.registry().find("ibr.render.swarp")->default_params().at("solver"), "per_frame");
}

// Params named once, and what views read: a node's params become the
// renderer's options through the same table the descriptor came from.
TEST_F(RenderNodes, NodeParamsAreTheRendererOptions) {
  for (const char* id : kTypes) {
    const NodeType* t = rt.registry().find(id);
    const auto m = render_ibr::method_of_type(id);
    ASSERT_TRUE(m.has_value()) << id;
    EXPECT_EQ(render_ibr::type_id(*m), id);
    EXPECT_EQ(render_ibr::node_param_table(*m).write(render_ibr::NodeParams{}), t->default_params()) << id;
  }
  EXPECT_FALSE(render_ibr::method_of_type("ibr.render.nope").has_value());
  json p = rt.registry().find("ibr.render.ulr")->default_params();
  p["proxy"] = "superpixels";
  p["views"] = 2;
  p["front_trust"] = 0.5;
  const render_ibr::NodeParams np = render_ibr::node_params(render_ibr::RenderMethod::ULR, p);
  EXPECT_EQ(np.options.proxy, render_ibr::Proxy::Superpixels);
  EXPECT_EQ(np.options.views, 2);
  EXPECT_EQ(np.options.front_trust, 0.5);
  json s = rt.registry().find("ibr.render.swarp")->default_params();
  s["solver"] = "prefactored";
  s["grid"] = 8;
  const render_ibr::NodeParams sp = render_ibr::node_params(render_ibr::RenderMethod::SWARP, s);
  EXPECT_EQ(sp.solver, warp::Solver::Prefactored);
  EXPECT_EQ(sp.options.warp.grid, 8);
}

TEST_F(RenderNodes, EachMethodRendersTheHeldOutViews) {
  for (const char* id : {"ibr.render.fplan", "ibr.render.plan", "ibr.render.swarp", "ibr.render.ulr"}) {
    const RunResult r = rt.run(chain(id, {{"timing_frames", 2}, {"warmup", 1}}));
    ASSERT_TRUE(r.ok()) << id << ": " << r.find("render")->error;
    const auto heldout = data::read_scene(rt.output(r, "scene", "heldout"));
    const auto info = data::read_renders(rt.output(r, "render", "renders"));
    ASSERT_EQ(info.frames.size(), heldout.cameras.size()) << id;
    EXPECT_EQ(info.timing.frames, 2 * static_cast<int>(heldout.cameras.size()));
    EXPECT_EQ(info.timing.warmup, 1);
    EXPECT_GT(info.timing.frame_ms_median, 0) << id;
    EXPECT_GE(info.timing.frame_ms_p95, info.timing.frame_ms_median) << id;
    EXPECT_GT(info.timing.gpu_ms_median, 0) << id;
    EXPECT_EQ(info.timing.gpu_clock, "GL_TIME_ELAPSED");
    EXPECT_FALSE(info.timing.synced) << "timed renders queue back to back by default";
    EXPECT_GT(info.timing.warp_ms_median, 0) << id;
    const json producer = rt.output(r, "render", "renders").meta().at("producer");
    EXPECT_EQ(producer.at("timed"), true) << id;
    EXPECT_FALSE(producer.at("gl_renderer").get<std::string>().empty()) << id;
    EXPECT_EQ(info.solver, std::string(id) == "ibr.render.swarp" ? "per_frame" : "none");
    for (std::size_t i = 0; i < info.frames.size(); ++i) {
      const auto& f = info.frames[i];
      EXPECT_EQ(f.name, heldout.cameras[i].name);
      EXPECT_EQ(f.image.cols, 128);
      EXPECT_EQ(f.image.rows, 96);
      EXPECT_FALSE(f.source_views.empty());
      EXPECT_GT(cv::countNonZero(f.coverage), f.coverage.total() / 2) << id << " " << f.name;
    }
    EXPECT_TRUE(info.extra.contains("renderer"));
  }
}

TEST_F(RenderNodes, SelectiveWithoutLabelsNamesThePort) {
  Graph g = chain("ibr.render.selective", {{"timing_frames", 0}, {"warmup", 0}});
  try {
    rt.run(g);
    FAIL() << "ran without labels";
  } catch (const GraphInvalid& e) {
    EXPECT_NE(std::string(e.what()).find("'labels'"), std::string::npos) << e.what();
  }
}

TEST_F(RenderNodes, SelectiveRendersWithLabels) {
  // Labels from a test node: every superpixel PLAN where it has a valid plane, else SWARP.
  rt.registry().add(NodeTypeBuilder("test.labels", 1)
                        .doc("labels from planes")
                        .input("superpixels", DataType::Superpixels, "segmentation")
                        .input("planes", DataType::Planes, "planes")
                        .output("labels", DataType::Labels, "labels")
                        .run([](NodeContext& ctx) {
                          const auto planes = data::read_planes(ctx.input("planes"));
                          std::vector<data::LabelView> views;
                          std::vector<cv::Mat> segs;
                          for (std::size_t i = 0; i < planes.size(); ++i) {
                            data::LabelView v{planes[i].name, {}};
                            for (const auto& p : planes[i].planes) {
                              data::SuperpixelLabel l;
                              l.label = (p.flags & data::kPlaneValid) ? 1 : (p.flags & data::kFrontoValid) ? 2 : -1;
                              l.probability = 0.8;
                              v.labels.push_back(l);
                            }
                            views.push_back(std::move(v));
                            segs.push_back(data::read_superpixel_labels(ctx.input("superpixels"), static_cast<int>(i)));
                          }
                          data::write_labels(ctx.output("labels"), views, segs);
                        })
                        .build(),
                    "test");
  Graph g = chain("ibr.render.selective",
                  {{"timing_frames", 0}, {"warmup", 0}, {"solver", "prefactored"}, {"sync_frames", true}});
  g.nodes.push_back(node("labels", "test.labels"));
  g.links.push_back(link("slic.superpixels -> labels.superpixels"));
  g.links.push_back(link("planes.planes -> labels.planes"));
  g.links.push_back(link("labels.labels -> render.labels"));
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.find("render")->error;
  const auto info = data::read_renders(rt.output(r, "render", "renders"));
  EXPECT_EQ(info.method, "Selective");
  EXPECT_EQ(info.solver, "prefactored");
  EXPECT_EQ(info.timing.frames, static_cast<int>(info.frames.size()));
  EXPECT_TRUE(info.timing.synced);
  // The factorisations are paid once before the first frame, and reported.
  const auto training = data::read_scene(rt.output(r, "scene", "scene"));
  EXPECT_EQ(info.timing.prepared_views, static_cast<int>(training.cameras.size()));
  EXPECT_GT(info.timing.prepare_ms, 0);
  EXPECT_GT(info.timing.prepare_ms_per_view, 0);
  for (const auto& f : info.frames) EXPECT_GT(f.gpu_ms, 0) << f.name;
  const json& by = info.extra.at("patches_by_method");
  EXPECT_GT(by.at("PLAN").get<long>() + by.at("SWARP").get<long>(), 0);
  EXPECT_EQ(by.at("FPLAN").get<long>(), 0);
}
