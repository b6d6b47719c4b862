// ibr.render.mixed through the registry and executor on the car street
// (ibrflow_test/car_street.h) with the car's true pose (ibr.eval.true_poses): the substituted car
// is closer to the truth on the car's pixels than selective IBR's, the
// background away from the car is selective IBR's, and without a posed car
// (or with car=selective) the node is the selective renderer.
#include "ibrflow/data/renders.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/eval_cars/nodes.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/render_ibr/nodes.h"
#include "ibrflow/render_mixed/nodes.h"
#include "ibrflow/render_mixed/view.h"
#include "ibrflow/data/view_camera.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/select_bayes/nodes.h"
#include "ibrflow_test/car_street.h"
#include "ibrflow_test/param_defaults.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iostream>
#include <map>

using namespace ibrflow;

namespace {

struct Chain {
  std::shared_ptr<test::Runtime> rt;  // keeps the artifacts
  RunResult result;
  std::map<std::string, data::RendersInfo> renders;
  cv::Mat truth;  // the held-out view's image
  cv::Mat car;    // its true car pixels
};

const Chain& chain() {
  static const Chain c = [] {
    Chain out;
    out.rt = std::make_shared<test::Runtime>();
    test::Runtime& rt = *out.rt;
    Registry& reg = rt.registry();
    register_segment_slic_nodes(reg);
    register_depth_samples_nodes(reg);
    register_depth_synthesis_nodes(reg);
    register_planes_nodes(reg);
    register_select_bayes_nodes(reg);
    register_render_ibr_nodes(reg);
    register_render_mixed_nodes(reg);
    register_eval_cars_nodes(reg);
    Graph g = test::car_street_graph(rt);
    using test::node;
    const json timing = {{"timing_frames", 0}, {"warmup", 0}};
    const auto with = [&](json p) {
      p.update(timing);
      return p;
    };
    for (auto n : {node("slic", "ibr.segment.slic"), node("samples", "ibr.depth.samples", {{"use_mesh", false}}),
                   node("synthesis", "ibr.depth.synthesis"), node("planes", "ibr.geometry.planes"),
                   node("labels", "ibr.select.bayes"), node("poses", "ibr.eval.true_poses"),
                   // The car's model left out of the database: the true car stays unposed.
                   node("db_without", "ibr.cad.database",
                        {{"models", (rt.dir() / "all").string()}, {"size", 64}, {"exclude", "suv"}}),
                   node("unposed", "ibr.eval.true_poses"), node("selective", "ibr.render.selective", timing),
                   node("as_selective", "ibr.render.mixed", with({{"car", "selective"}})),
                   node("mixed", "ibr.render.mixed", with({{"car_mesh", "aligned"}})),
                   node("absent", "ibr.render.mixed", with({{"car_mesh", "aligned"}}))})
      g.nodes.push_back(n);
    for (const char* l :
         {"street.scene -> slic.scene", "street.scene -> samples.scene", "slic.superpixels -> samples.superpixels",
          "street.scene -> synthesis.scene", "slic.superpixels -> synthesis.superpixels",
          "samples.depth_samples -> synthesis.depth_samples", "street.scene -> planes.scene",
          "slic.superpixels -> planes.superpixels", "synthesis.depth_samples -> planes.depth_samples",
          "street.scene -> labels.scene", "slic.superpixels -> labels.superpixels",
          "synthesis.depth_samples -> labels.depth_samples", "planes.planes -> labels.planes",
          "street.truth -> poses.truth", "db.database -> poses.database", "street.truth -> unposed.truth",
          "db_without.database -> unposed.database"})
      g.links.push_back(test::link(l));
    for (const std::string& r : std::vector<std::string>{"selective", "as_selective", "mixed", "absent"}) {
      for (const std::string& l :
           {"street.scene -> " + r + ".scene", "street.heldout -> " + r + ".cameras",
            "slic.superpixels -> " + r + ".superpixels", "synthesis.depth_samples -> " + r + ".depth_samples",
            "planes.planes -> " + r + ".planes", "labels.labels -> " + r + ".labels"})
        g.links.push_back(test::link(l));
      if (r != "selective") g.links.push_back(test::link("db.database -> " + r + ".database"));
    }
    g.links.push_back(test::link("poses.poses -> as_selective.poses"));
    g.links.push_back(test::link("poses.poses -> mixed.poses"));
    g.links.push_back(test::link("unposed.poses -> absent.poses"));
    out.result = rt.run(g);
    const RunResult& r = out.result;
    for (const auto& n : r.nodes)
      if (!n.error.empty()) throw std::runtime_error(n.node + ": " + n.error);
    for (const char* id : {"selective", "as_selective", "mixed", "absent"})
      out.renders[id] = data::read_renders(rt.output(r, id, "renders"));
    const data::Truth truth = data::read_truth(rt.output(r, "street", "truth"), {false, false, false, true});
    const std::string& name = out.renders["mixed"].frames.at(0).name;
    for (const auto& v : truth.views)
      if (v.name == name) out.car = v.instance > 0;
    const Artifact held = rt.output(r, "street", "heldout");
    for (const auto& cam : data::read_scene(held).cameras)
      if (cam.name == name) out.truth = data::read_scene_image(held, cam);
    return out;
  }();
  return c;
}

double psnr_in(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  d.convertTo(d, CV_64FC3);
  d = d.mul(d);
  const double n = 3.0 * cv::countNonZero(mask);
  const cv::Scalar s = cv::sum(d.setTo(0, ~mask));
  const double mse = (s[0] + s[1] + s[2]) / n;
  return 10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-12));
}

}  // namespace

static void WithoutSubstitutionItIsTheSelectiveRenderer() {
  const Chain& c = chain();
  const auto& sel = c.renders.at("selective").frames.at(0).image;
  EXPECT_EQ(cv::norm(c.renders.at("as_selective").frames.at(0).image, sel, cv::NORM_INF), 0);
  EXPECT_EQ(c.renders.at("as_selective").method, "Selective");
  EXPECT_EQ(c.renders.at("as_selective").extra["mixed"]["dropped_total"], 0);
}

static void NoPosedCarDrawsTheBackgroundAloneWithNoCarWork() {
  const Chain& c = chain();
  const auto& absent = c.renders.at("absent");
  EXPECT_EQ(cv::norm(absent.frames.at(0).image, c.renders.at("selective").frames.at(0).image, cv::NORM_INF), 0);
  EXPECT_EQ(absent.extra["mixed"]["cars"].size(), 0U);
  EXPECT_EQ(absent.extra["mixed"]["dropped_total"], 0);
}

static void TheSubstitutedCarIsCloserToTheTruthOnItsPixels() {
  const Chain& c = chain();
  ASSERT_GT(cv::countNonZero(c.car), 2000) << "the car shows in the held-out view";
  const auto& sel = c.renders.at("selective").frames.at(0);
  const auto& mixed = c.renders.at("mixed");
  const auto& mix = mixed.frames.at(0);
  EXPECT_EQ(mixed.method, "Mixed_aligned");
  EXPECT_EQ(mixed.extra["mixed"]["cars"].size(), 1U);
  EXPECT_GT(mixed.extra["mixed"]["dropped_total"].get<int>(), 10) << "the car's superpixels in the sources";
  const double p_sel = psnr_in(sel.image, c.truth, c.car), p_mix = psnr_in(mix.image, c.truth, c.car);
  std::cout << "car pixels: selective " << p_sel << " dB, mixed " << p_mix << " dB\n";
  EXPECT_GT(p_mix, p_sel + 5.0) << "with its true pose and mesh the car is drawn from the photos";
  // Away from the car (40 px around its true pixels) the background is
  // selective IBR's: the dropped superpixels lay on the car.
  cv::Mat near_car, diff;
  cv::dilate(c.car, near_car, cv::getStructuringElement(cv::MORPH_RECT, {81, 81}));
  cv::absdiff(mix.image, sel.image, diff);
  const double away = cv::mean(diff, ~near_car)[1];
  std::cout << "mean difference away from the car: " << away << "\n";
  EXPECT_LT(away, 1.0);
}

static void ItsViewRendersTheNodesFramesInItsModes() {
  const Chain& c = chain();
  test::Runtime& rt = *c.rt;
  ViewRequest req;
  req.node = "mixed";
  req.type = "ibr.render.mixed";
  for (const auto& [port, from] :
       std::map<std::string, std::pair<std::string, std::string>>{{"scene", {"street", "scene"}},
                                                                  {"superpixels", {"slic", "superpixels"}},
                                                                  {"depth_samples", {"synthesis", "depth_samples"}},
                                                                  {"planes", {"planes", "planes"}},
                                                                  {"labels", {"labels", "labels"}},
                                                                  {"poses", {"poses", "poses"}},
                                                                  {"database", {"db", "database"}}})
    req.inputs.emplace(port, rt.output(c.result, from.first, from.second));
  render_mixed::MixedParams p;
  p.car_mesh = render_mixed::CarMesh::Aligned;
  req.params = render_mixed::param_table().write(p);
  const auto& node_frame = c.renders.at("mixed").frames.at(0);
  const ViewCamera cam = data::to_view_camera(node_frame.camera);
  std::map<std::string, cv::Mat> shown;
  gl::RenderThread::shared().run([&] {
    auto view = render_mixed::make_mixed_view(req);
    EXPECT_EQ(view->mode(), "Mixed");
    EXPECT_EQ(view->anchors().size(), 9U);
    for (const char* mode : {"Mixed", "Background", "Cars", "Selective"}) {
      view->set_mode(mode);
      const ViewFrame f = view->render(cam);
      cv::Mat bgra(f.height, f.width, CV_8UC4);
      glGetTextureImage(f.texture, 0, GL_BGRA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(bgra.total() * 4), bgra.data);
      cv::cvtColor(bgra, shown[mode], cv::COLOR_BGRA2BGR);
    }
    EXPECT_THROW(view->set_mode("FPLAN"), std::invalid_argument);
    EXPECT_THROW(view->set_switch("labels", true), std::invalid_argument);
  });
  EXPECT_LE(cv::norm(shown["Mixed"], node_frame.image, cv::NORM_INF), 1) << "the view draws what the node rendered";
  EXPECT_LE(cv::norm(shown["Selective"], c.renders.at("selective").frames.at(0).image, cv::NORM_INF), 1);
  cv::Mat diff;
  cv::absdiff(shown["Background"], shown["Mixed"], diff);
  EXPECT_GT(cv::mean(diff, c.car)[1], 5.0) << "the background lacks the car";
  EXPECT_LT(cv::mean(diff, ~c.car)[1], 1.0);
}

TEST(MixedNode, DefaultsAreTheOptionsStruct) {
  test::Runtime rt;
  register_render_mixed_nodes(rt.registry());
  test::expect_struct_defaults(rt.registry(), "ibr.render.mixed", render_mixed::param_table());
}

// One test for the checks that share the chain's run: ctest runs each test in its own process, so separate tests would
// run the chain once each.
TEST(MixedNode, OnTheCarStreet) {
  {
    SCOPED_TRACE("WithoutSubstitutionItIsTheSelectiveRenderer");
    WithoutSubstitutionItIsTheSelectiveRenderer();
  }
  {
    SCOPED_TRACE("NoPosedCarDrawsTheBackgroundAloneWithNoCarWork");
    NoPosedCarDrawsTheBackgroundAloneWithNoCarWork();
  }
  {
    SCOPED_TRACE("TheSubstitutedCarIsCloserToTheTruthOnItsPixels");
    TheSubstitutedCarIsCloserToTheTruthOnItsPixels();
  }
  {
    SCOPED_TRACE("ItsViewRendersTheNodesFramesInItsModes");
    ItsViewRendersTheNodesFramesInItsModes();
  }
}
