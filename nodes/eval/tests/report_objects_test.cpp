// ibr.eval.report's objects section (input 'objects': an ibr.eval.objects
// output), on a Metrics artifact written in that node's form.
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"

#include "eval_source.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/fsutil.h"
#include "ibrflow_test/runtime.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

// Two cars, one with a crop; AP 0.75, retrieval undefined.
NodeType objects_metrics_node() {
  return NodeTypeBuilder("test.objects_metrics", 1)
      .doc("object-chain metrics in ibr.eval.objects' form")
      .output("metrics", DataType::Metrics, "objects.* values, tables, one crop")
      .run([](NodeContext& ctx) {
        ArtifactWriter& out = ctx.output("metrics");
        data::Metrics m;
        m.set("objects.detection_ap50", 0.75);
        m.set("objects.cars", 2);
        data::MetricsTable& v = m.table("objects_per_view");
        v.columns = {"view", "cars", "ap50"};
        v.rows.push_back({"view_0", 2, 0.75});
        data::MetricsTable& c = m.table("objects_per_car");
        c.columns = {"car", "name", "found", "crop"};
        c.rows.push_back({1, "sedan", true, "objects/car_1.png"});
        c.rows.push_back({2, "van", false, nullptr});
        cv::imwrite(out.path("objects/car_1.png").string(), cv::Mat(20, 60, CV_8UC3, cv::Scalar(0, 0, 200)));
        data::write_metrics(out, m);
        out.meta()["objects"] = {{"detection_ap50", 0.75}, {"cars", 2}, {"retrieval_top1", nullptr}};
        out.meta()["notes"] = {"no poses linked: retrieval and pose figures undefined"};
      })
      .build();
}

class ReportObjects : public ::testing::Test {
 protected:
  void SetUp() override {
    register_eval_nodes(rt.registry());
    rt.registry().add(test::eval_source_node(), "test");
    rt.registry().add(objects_metrics_node(), "test");
  }
  test::Runtime rt;
};

}  // namespace

TEST_F(ReportObjects, SectionHoldsTheFiguresNotesTablesAndCrops) {
  Graph g;
  g.id = "objects_report";
  g.base_dir = rt.dir();
  g.nodes.push_back(node("src", "test.eval_source"));
  g.nodes.push_back(node("m", "ibr.eval.metrics"));
  g.nodes.push_back(node("objects", "test.objects_metrics"));
  g.nodes.push_back(node("report", "ibr.eval.report"));
  g.links.push_back(link("src.fplan -> m.renders"));
  g.links.push_back(link("src.heldout -> m.reference"));
  g.links.push_back(link("m.metrics -> report.metrics"));
  g.links.push_back(link("objects.metrics -> report.objects"));
  const RunResult res = rt.run(g);
  ASSERT_TRUE(res.ok()) << res.find("report")->error;
  const Artifact a = rt.output(res, "report", "report");
  const auto j = eval::sorted_json::parse(read_file(a.file("report.json")));
  EXPECT_EQ(j.at("objects"), eval::sorted_json({{"cars", 2}, {"detection_ap50", 0.75}, {"retrieval_top1", nullptr}}));
  EXPECT_EQ(j.at("objects_notes").size(), 1u);
  EXPECT_TRUE(j.at("methods").contains("FPLAN"));
  const std::string html = read_file(a.file("report.html"));
  for (const char* id :
       {"id=\"objects\"", "id=\"objects-per-view\"", "id=\"objects-per-car\"", "objects.detection_ap50"})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_NE(html.find("car 1 (sedan)"), std::string::npos);
  EXPECT_EQ(html.find("objects/car_1.png"), std::string::npos) << "crops are embedded, the crop column left out";
  // FPLAN's 3 heat maps and the crop.
  EXPECT_EQ(count(html, "src=\"data:image/png;base64,"), 4u);
}

TEST_F(ReportObjects, ObjectsAloneMakeAReportAndNothingLinkedFails) {
  Graph g;
  g.id = "objects_only";
  g.base_dir = rt.dir();
  g.nodes.push_back(node("objects", "test.objects_metrics"));
  g.nodes.push_back(node("report", "ibr.eval.report"));
  g.links.push_back(link("objects.metrics -> report.objects"));
  const RunResult res = rt.run(g);
  ASSERT_TRUE(res.ok()) << res.find("report")->error;
  const auto j = eval::sorted_json::parse(read_file(rt.output(res, "report", "report").file("report.json")));
  EXPECT_EQ(j.at("objects").at("detection_ap50"), 0.75);
  EXPECT_TRUE(j.at("methods").empty());

  Graph empty;
  empty.id = "nothing";
  empty.base_dir = rt.dir();
  empty.nodes.push_back(node("report", "ibr.eval.report"));
  const RunResult bad = rt.run(empty);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.find("report")->error.find("input 'metrics' has no links"), std::string::npos);
}

TEST(ReportObjectsData, MetricsWithoutTheSummaryAreRefused) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "m", DataType::Metrics);
  data::write_metrics(w, data::Metrics{});
  const Artifact a = w.finish();
  try {
    eval::summarize_objects(a, "input 'objects'");
    FAIL() << "no throw";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("input 'objects' has no 'objects'"), std::string::npos);
  }
  ArtifactWriter w2(tmp / "m2", DataType::Metrics);
  data::write_metrics(w2, data::Metrics{});
  w2.meta()["objects"] = {{"cars", 0}};
  eval::ReportData d;
  d.objects = eval::summarize_objects(w2.finish(), "x");
  const auto j = eval::report_json(d, 0);
  EXPECT_EQ(j.at("objects").at("cars"), 0);
  EXPECT_NE(eval::report_html(d, {}).find("id=\"objects\""), std::string::npos);
}

TEST(ReportCarsData, TheAlignedCarsSectionHoldsItsFiguresAndTable) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "c", DataType::Metrics);
  data::Metrics m;
  m.set("cars.iou_aligned", 0.9);
  data::MetricsTable& t = m.table("cars_per_car");
  t.columns = {"car", "name", "iou_aligned"};
  t.rows.push_back({1, "sedan", 0.9});
  data::write_metrics(w, m);
  w.meta()["cars"] = {{"iou_initial", 0.7}, {"iou_aligned", 0.9}, {"seconds_per_car", nullptr}};
  w.meta()["notes"] = {"a note"};
  eval::ReportData d;
  d.cars = eval::summarize_cars(w.finish(), "input 'cars'");
  const auto j = eval::report_json(d, 0);
  EXPECT_EQ(j.at("cars").at("iou_aligned"), 0.9);
  EXPECT_EQ(j.at("cars").at("seconds_per_car"), nullptr);
  EXPECT_EQ(j.at("cars_notes").size(), 1u);
  EXPECT_FALSE(j.at("cars").contains("car_psnr_selective")) << "no run scored car pixels";
  const std::string html = eval::report_html(d, {});
  for (const char* id : {"id=\"cars\"", "id=\"cars-per-car\"", "cars.iou_initial", "a note"})
    EXPECT_NE(html.find(id), std::string::npos) << id;

  ArtifactWriter bad(tmp / "b", DataType::Metrics);
  data::write_metrics(bad, data::Metrics{});
  try {
    eval::summarize_cars(bad.finish(), "input 'cars'");
    FAIL() << "no throw";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("input 'cars' has no 'cars'"), std::string::npos);
  }
}

TEST(ReportCarsData, CarPixelFiguresOfEachRunAgainstSelectiveOnTheSameCameras) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "c", DataType::Metrics);
  data::write_metrics(w, data::Metrics{});
  w.meta()["cars"] = {{"iou_aligned", 0.9}};
  eval::ReportData d;
  d.cars = eval::summarize_cars(w.finish(), "input 'cars'");
  const auto run = [](const std::string& name, double psnr_car, double ms) {
    eval::RunSummary r;
    r.name = r.method = name;
    r.values = {{"psnr_car", psnr_car}, {"ssim_car", psnr_car / 100}, {"frame_ms_median", ms}};
    return r;
  };
  d.runs = {run("Selective", 20, 100), run("Mixed", 23, 120), run("Selective far", 15, 80), run("Mixed far", 21, 0)};
  eval::RunSummary plain;
  plain.name = "ULR";  // no car pixels scored: no keys
  d.runs.push_back(plain);
  const auto c = eval::report_json(d, 0).at("cars");
  EXPECT_EQ(c.at("iou_aligned"), 0.9);
  EXPECT_EQ(c.at("car_psnr_selective"), 20);
  EXPECT_EQ(c.at("car_psnr_mixed"), 23);
  EXPECT_EQ(c.at("car_psnr_selective_far"), 15);
  EXPECT_EQ(c.at("car_psnr_mixed_far"), 21);
  EXPECT_DOUBLE_EQ(c.at("car_ssim_mixed").get<double>(), 0.23);
  EXPECT_DOUBLE_EQ(c.at("car_psnr_gain_mixed").get<double>(), 3);
  EXPECT_DOUBLE_EQ(c.at("car_psnr_gain_mixed_far").get<double>(), 6) << "against Selective far, not Selective";
  EXPECT_DOUBLE_EQ(c.at("frame_ratio_mixed").get<double>(), 1.2);
  EXPECT_FALSE(c.contains("frame_ratio_selective_far")) << "Selective is not compared with itself";
  EXPECT_FALSE(c.contains("car_psnr_gain_selective"));
  EXPECT_FALSE(c.contains("car_psnr_ulr"));
  // A frame time of 0 is a frame time not measured, not a ratio of 0.
  EXPECT_TRUE(c.contains("car_psnr_gain_mixed_far"));
  EXPECT_FALSE(c.contains("frame_ratio_mixed_far"));
}

TEST(ReportGeometry, WhereTheTrainingViewsPointsCameFrom) {
  test::TempDir tmp;
  const auto samples = [&](const std::string& dir, const std::string& type, double fraction) {
    ArtifactWriter w(tmp / dir, DataType::DepthSamples);
    w.meta()["producer"] = {{"type", type}};
    w.meta()["fraction_with_3_samples"] = fraction;
    return w.finish();
  };
  const Artifact real = samples("a", "ibr.depth.samples", 0.62), synth = samples("b", "ibr.depth.synthesis", 0.99);
  data::Scene s;
  s.points.resize(7);
  s.format = "colmap";
  auto g = eval::geometry_of(&s, {&real, &synth});
  EXPECT_EQ(g.at("points"), 7);
  EXPECT_EQ(g.at("source"), "sparse");
  EXPECT_EQ(g.at("superpixels_with_3_samples"), 0.62) << "the real samples', not the synthesis'";
  s.extra["points_source"] = "ibr.mvs.fuse";
  EXPECT_EQ(eval::geometry_of(&s, {}).at("source"), "mvs");
  EXPECT_FALSE(eval::geometry_of(&s, {}).contains("superpixels_with_3_samples"));
  s.extra.erase("points_source");
  s.format = "synthetic";
  EXPECT_EQ(eval::geometry_of(&s, {}).at("source"), "simulated");
  EXPECT_TRUE(eval::geometry_of(nullptr, {&real}).empty());
  eval::ReportData d;
  EXPECT_FALSE(eval::report_json(d, 0).contains("geometry")) << "no training scene linked";
  d.geometry = g;
  EXPECT_EQ(eval::report_json(d, 0).at("geometry").at("source"), "sparse");
}

// The depth-error labels' and correction's figures go to report.json
// depth.* as ibr.eval.depth_errors wrote them in its meta.
TEST(ReportDepthData, TheDepthMetaBecomesReportJsonDepth) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "d", DataType::Metrics);
  data::write_metrics(w, data::Metrics{});
  w.meta()["depth"] = {{"recall_missing_occluder", 0.1}, {"psnr_with_correction", 27.5}, {"abs_error_after", 0.002}};
  eval::ReportData d;
  d.depth = eval::summarize_depth(w.finish(), "input 'depth'");
  const auto j = eval::report_json(d, 0);
  EXPECT_EQ(j.at("depth").at("recall_missing_occluder"), 0.1);
  EXPECT_EQ(j.at("depth").at("psnr_with_correction"), 27.5);
  EXPECT_FALSE(eval::report_json(eval::ReportData{}, 0).contains("depth")) << "absent unless linked";
  ArtifactWriter bad(tmp / "b", DataType::Metrics);
  data::write_metrics(bad, data::Metrics{});
  try {
    eval::summarize_depth(bad.finish(), "input 'depth'");
    FAIL() << "no throw";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("ibr.eval.depth_errors"), std::string::npos) << e.what();
  }
}

// The harmonization's figures go to report.json color.* and report.html.
TEST(ReportColorData, TheColorMetaBecomesReportJsonColorAndAnHtmlSection) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "c", DataType::Metrics);
  data::Metrics m;
  data::MetricsTable& t = m.table("views");
  t.columns = {"view", "gain_r"};
  t.rows.push_back({"v0", 1.25});
  data::write_metrics(w, m);
  w.meta()["color"] = {{"spread_before", 11.0}, {"spread_after", 5.5}};
  eval::ReportData d;
  d.color = eval::summarize_color(w.finish(), "input 'color'");
  const auto j = eval::report_json(d, 0);
  EXPECT_EQ(j.at("color").at("spread_before"), 11.0);
  EXPECT_EQ(j.at("color").at("spread_after"), 5.5);
  const std::string html = eval::report_html(d, {});
  EXPECT_NE(html.find("color.spread_after"), std::string::npos);
  EXPECT_NE(html.find("id=\"color-per-view\""), std::string::npos);
  EXPECT_FALSE(eval::report_json(eval::ReportData{}, 0).contains("color")) << "absent unless linked";
  ArtifactWriter fw(tmp / "f", DataType::Metrics);
  data::write_metrics(fw, data::Metrics{});
  fw.meta()["floor"] = {{"found", true}, {"superpixels", 0.26}};
  d.floor = eval::summarize_floor(fw.finish(), "input 'floor'");
  EXPECT_EQ(eval::report_json(d, 0).at("floor").at("found"), true);
  EXPECT_NE(eval::report_html(d, {}).find("floor.superpixels"), std::string::npos);
  ArtifactWriter pw(tmp / "p", DataType::Metrics);
  data::Metrics pm;
  pm.table("materials") = {{"material", "pixels", "covered", "median_rel_error", "within"},
                           {{"ground", 10, 1.0, 0.01, 0.9}}};
  data::write_metrics(pw, pm);
  pw.meta()["plane_depth"] = {{"ground_within", 0.9}, {"views", 3}};
  d.plane_depth = eval::summarize_plane_depth(pw.finish(), "input 'plane_depth'");
  EXPECT_EQ(eval::report_json(d, 0).at("plane_depth").at("ground_within"), 0.9);
  EXPECT_NE(eval::report_html(d, {}).find("plane_depth.ground_within"), std::string::npos);
  EXPECT_NE(eval::report_html(d, {}).find("id=\"plane-depth-per-material\""), std::string::npos);
  ArtifactWriter bad(tmp / "b", DataType::Metrics);
  data::write_metrics(bad, data::Metrics{});
  const Artifact b = bad.finish();
  EXPECT_THROW(eval::summarize_color(b, "input 'color'"), NodeError);
  EXPECT_THROW(eval::summarize_plane_depth(b, "input 'plane_depth'"), NodeError);
}

// report.html's depth section: the figures, the confusion table and the
// label maps beside the true classes that ibr.eval.depth_errors wrote.
TEST(ReportDepthData, TheHtmlShowsTheFiguresTheConfusionAndTheClassMaps) {
  test::TempDir tmp;
  ArtifactWriter w(tmp / "d", DataType::Metrics);
  data::Metrics m;
  data::MetricsTable& t = m.table("confusion");
  t.columns = {"true class", "labelled reconstructed"};
  t.rows.push_back({"missing_occluder", 17});
  data::write_metrics(w, m);
  cv::imwrite(w.path("classes_0.png").string(), cv::Mat(4, 8, CV_8UC3, cv::Scalar(60, 220, 60)));
  w.meta()["depth"] = {{"recall_missing_occluder", 0.25}};
  w.meta()["class_maps"] =
      json::array({{{"view", "view_03"}, {"file", "classes_0.png"}}, {{"view", "gone"}, {"file", "absent.png"}}});
  eval::ReportData d;
  d.depth = eval::summarize_depth(w.finish(), "input 'depth'");
  ASSERT_EQ(d.depth->crops.size(), 1U) << "a listed map that is not in the artifact is skipped";
  EXPECT_EQ(d.depth->crops[0].first, "view_03");
  eval::HtmlImages im;
  im.depth_maps.emplace_back("view_03", "data:image/png;base64,AAAA");
  const std::string html = eval::report_html(d, im);
  EXPECT_NE(html.find("depth.recall_missing_occluder"), std::string::npos);
  EXPECT_NE(html.find("id=\"depth-confusion\""), std::string::npos);
  EXPECT_NE(html.find("<td>17</td>"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,AAAA"), std::string::npos);
  EXPECT_EQ(eval::report_html(eval::ReportData{}, {}).find("Depth errors"), std::string::npos)
      << "absent unless linked";
}
