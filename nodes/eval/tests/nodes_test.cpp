// ibr.eval.metrics and ibr.eval.report through the real registry, executor
// and cache, on artifacts written by test.eval_source.
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"

#include "eval_source.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/image/quality.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "metrics_table.h"
#include "ibrflow_test/preprocess_source.h"  // expect_documented

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <regex>
#include <set>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

double offset_db(int offset) { return 20 * std::log10(255.0 / offset); }

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + what.size())) ++n;
  return n;
}

class EvalNodes : public ::testing::Test {
 protected:
  void SetUp() override {
    register_eval_nodes(rt.registry());
    rt.registry().add(test::eval_source_node(), "test");
  }

  static std::string metrics_id(const test::SourceRun& r) { return std::string("m_") + r.port; }

  // src -> one metrics node per run -> report; `runs` picks and orders the runs
  // linked into the report, `render_runs` those linked as its renders.
  Graph graph(const std::vector<std::size_t>& runs, const std::vector<std::size_t>& render_runs,
              bool optional_inputs = true, json source_params = json::object()) {
    Graph g;
    g.id = "eval";
    g.base_dir = rt.dir();
    g.nodes.push_back(node("src", "test.eval_source", std::move(source_params)));
    for (const auto& r : test::kRuns) {
      g.nodes.push_back(node(metrics_id(r), "ibr.eval.metrics"));
      g.links.push_back(link("src." + std::string(r.port) + " -> " + metrics_id(r) + ".renders"));
      g.links.push_back(link("src.heldout -> " + metrics_id(r) + ".reference"));
      g.links.push_back(link("src.truth -> " + metrics_id(r) + ".truth"));
      if (link_training) g.links.push_back(link("src.training -> " + metrics_id(r) + ".training"));
    }
    g.nodes.push_back(node("report", "ibr.eval.report"));
    for (std::size_t i : runs) g.links.push_back(link(metrics_id(test::kRuns[i]) + ".metrics -> report.metrics"));
    for (std::size_t i : render_runs)
      g.links.push_back(link("src." + std::string(test::kRuns[i].port) + " -> report.renders"));
    if (optional_inputs) {
      g.links.push_back(link("src.labels -> report.labels"));
      g.links.push_back(link("src.heldout -> report.reference"));
    }
    return g;
  }

  Graph full_graph() { return graph({0, 1, 2, 3, 4}, {0, 1, 2, 3, 4}); }

  test::Runtime rt;
  bool link_training = false;  // src.training -> every metrics node's training
};

}  // namespace

TEST_F(EvalNodes, EveryParamIsDocumented) {
  for (const char* id : {"ibr.eval.metrics", "ibr.eval.report", "ibr.eval.seeds"}) {
    const NodeType* t = rt.registry().find(id);
    ASSERT_NE(t, nullptr) << id;
    test::expect_documented(*t);
  }
  const NodeType* r = rt.registry().find("ibr.eval.report");
  EXPECT_TRUE(r->find_input("metrics")->multi);
  EXPECT_TRUE(r->find_input("renders")->multi);
  EXPECT_FALSE(r->find_input("renders")->required);
}

TEST_F(EvalNodes, DefaultsAreTheOptionsStructs) {
  test::expect_struct_defaults(rt.registry(), "ibr.eval.metrics", eval::metrics_params());
  test::expect_struct_defaults(rt.registry(), "ibr.eval.report", eval::report_params());
  test::expect_struct_defaults(rt.registry(), "ibr.eval.seeds", eval::seeds_params());
}

TEST_F(EvalNodes, MetricsMeasureEachRunAgainstReferenceAndTruth) {
  const RunResult res = rt.run(full_graph(), {"m_swarp", "m_swarp_pre", "m_fplan"});
  ASSERT_TRUE(res.ok()) << res.find("m_swarp")->error;
  const Artifact a = rt.output(res, "m_swarp", "metrics");
  const data::Metrics m = data::read_metrics(a);
  const double masked = offset_db(4);
  EXPECT_NEAR(*m.get("psnr_masked"), masked, 1e-9);
  // The black uncovered columns pull the full-frame PSNR well below.
  EXPECT_LT(*m.get("psnr"), masked - 3);
  EXPECT_LT(*m.get("ssim"), *m.get("ssim_masked"));
  EXPECT_DOUBLE_EQ(*m.get("coverage"), 0.75);
  EXPECT_EQ(*m.get("masked_empty_frames"), 0);
  EXPECT_EQ(*m.get("frame_ms_median"), 20.0);
  EXPECT_EQ(*m.get("frame_ms_p95"), 30.0);
  // Facade and ground lie in the covered columns; the car reaches into the uncovered ones.
  EXPECT_NEAR(*m.get("psnr_facade"), masked, 1e-9);
  EXPECT_NEAR(*m.get("psnr_ground"), masked, 1e-9);
  EXPECT_LT(*m.get("psnr_car"), masked - 3);
  EXPECT_FALSE(m.get("psnr_vegetation").has_value());
  // SSIM inside each material: the car's black columns cost it structure too.
  EXPECT_GT(*m.get("ssim_facade"), *m.get("ssim_car"));
  EXPECT_LE(*m.get("ssim_facade"), 1.0);
  EXPECT_FALSE(m.get("ssim_vegetation").has_value());
  EXPECT_NEAR(*m.get("depth_abs_rel"), 0.02, 1e-6);
  EXPECT_EQ(*m.get("depth_within_1pct"), 0.0);
  EXPECT_EQ(*m.get("depth_within_5pct"), 1.0);
  EXPECT_EQ(*m.get("depth_pixels"), 3.0 * test::kH * test::kCovered);
  EXPECT_EQ(a.meta().at("method"), "SWARP");
  EXPECT_EQ(a.meta().at("solver"), "per_frame");
  EXPECT_EQ(a.meta().at("name"), "SWARP");

  const data::MetricsTable* t = m.find_table("per_frame");
  ASSERT_NE(t, nullptr);
  ASSERT_EQ(t->rows.size(), test::kHeldOut.size());
  for (std::size_t i = 0; i < t->rows.size(); ++i) {
    EXPECT_EQ(t->rows[i][0], test::kHeldOut[i]);
    const std::string heat = t->rows[i].back().get<std::string>();
    const cv::Mat h = cv::imread(a.file(heat).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(h.size(), cv::Size(test::kW, test::kH)) << heat;
    // Uncovered black pixels are far off the reference: hotter than the covered ones.
    EXPECT_NE(h.at<cv::Vec3b>(0, 0), h.at<cv::Vec3b>(0, test::kW - 1));
  }

  const data::Metrics pre = data::read_metrics(rt.output(res, "m_swarp_pre", "metrics"));
  ASSERT_NE(pre.find_table("run"), nullptr);
  EXPECT_EQ(pre.find_table("run")->rows.at(0).at(0), "SWARP_prefactored");
  EXPECT_NEAR(*pre.get("psnr_masked"), offset_db(5), 1e-9);
  // No depth in these renders: no depth values, a null depth cell.
  EXPECT_FALSE(pre.get("depth_abs_rel").has_value());
  const auto& cols = pre.find_table("per_frame")->columns;
  const auto depth_col = std::find(cols.begin(), cols.end(), "depth_abs_rel") - cols.begin();
  EXPECT_TRUE(pre.find_table("per_frame")->rows.at(0).at(static_cast<std::size_t>(depth_col)).is_null());
  EXPECT_EQ(rt.output(res, "m_fplan", "metrics").meta().at("solver"), "");
}

TEST_F(EvalNodes, ReportHoldsEveryMethodAndView) {
  const RunResult res = rt.run(full_graph());
  ASSERT_TRUE(res.ok()) << res.find("report")->error;
  const Artifact a = rt.output(res, "report", "report");
  const std::string text = read_file(a.file("report.json"));
  const auto j = eval::sorted_json::parse(text);
  EXPECT_EQ(j.dump(2) + "\n", text) << "keys must be sorted";
  EXPECT_EQ(j.at("scene"), "eval test scene");
  EXPECT_EQ(j.at("views_held_out"), 3);
  EXPECT_EQ(j.at("views"), eval::sorted_json(test::kHeldOut));
  std::set<std::string> names;
  for (const auto& [k, v] : j.at("methods").items()) {
    names.insert(k);
    for (const char* key :
         {"psnr", "ssim", "psnr_masked", "ssim_masked", "coverage", "frame_ms_median", "frame_ms_p95"})
      EXPECT_TRUE(v.at(key).is_number()) << k << "." << key;
    EXPECT_EQ(v.at("frames").size(), 3u);
  }
  EXPECT_EQ(names, (std::set<std::string>{"FPLAN", "PLAN", "SWARP", "SWARP_prefactored", "Selective"}));
  EXPECT_NEAR(j["methods"]["Selective"]["psnr_masked"].get<double>(), offset_db(6), 1e-9);
  EXPECT_NEAR(j["methods"]["FPLAN"]["fps"].get<double>(), 500.0, 1e-9);
  EXPECT_NEAR(j.at("speedup").at("selective_over_swarp").get<double>(), 4.0, 1e-12);
  EXPECT_NEAR(j.at("speedup").at("selective_over_swarp_prefactored").get<double>(), 1.6, 1e-12);
  EXPECT_NEAR(j.at("speedup").at("selective_ms_over_fplan_ms").get<double>(), 2.5, 1e-12);
  EXPECT_EQ(j.at("pareto"), eval::sorted_json({"FPLAN", "SWARP", "SWARP_prefactored", "Selective"}));
  EXPECT_FALSE(j["methods"]["PLAN"]["pareto"].get<bool>());
  EXPECT_NEAR(j.at("label_proportions").at("FPLAN").at("mean").get<double>(), 37.5, 1e-9);
  EXPECT_NEAR(j.at("label_proportions_per_view").at(0).at("none").get<double>(), 25.0, 1e-9);
  EXPECT_GT(j.at("peak_rss_mb").get<double>(), 0.0);
  // No training views linked: the groups are unknown, not empty.
  EXPECT_TRUE(j.at("views_interpolated").is_null());
  EXPECT_TRUE(j.at("views_extrapolated").is_null());
  EXPECT_FALSE(j["methods"]["SWARP"].contains("psnr_interpolated"));
  EXPECT_TRUE(j["methods"]["SWARP"].at("psnr_color_fit").is_number());

  const std::string csv = read_file(a.file("report.csv"));
  EXPECT_EQ(count(csv, "\n"), 6u);
  EXPECT_EQ(csv.rfind("name,method,solver,psnr,ssim,", 0), 0u);
  EXPECT_NE(csv.find("\nSWARP_prefactored,SWARP,prefactored,"), std::string::npos);
  EXPECT_NE(csv.find("\nPLAN,PLAN,,"), std::string::npos);

  const std::string html = read_file(a.file("report.html"));
  for (const char* id : {"id=\"label-proportions\"", "id=\"frame-rates\"", "id=\"quality\"", "<svg id=\"scatter\""})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_EQ(html.find("id=\"view-groups\""), std::string::npos);
  EXPECT_NE(html.find("mean &plusmn; std"), std::string::npos);
  EXPECT_EQ(count(html, "class=\"strip\""), 3u);
  for (const auto& v : test::kHeldOut) EXPECT_NE(html.find("data-view=\"" + v + "\""), std::string::npos) << v;
  EXPECT_EQ(count(html, "<circle class=\"front\""), 4u);
  EXPECT_EQ(count(html, "<circle class=\"other\""), 1u);
  // 3 ground truths, 5 x 3 renders, 5 x 3 heat maps, 2 label maps.
  EXPECT_EQ(count(html, "src=\"data:image/png;base64,"), 35u);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  const std::string text_only = std::regex_replace(html, std::regex("data:image/png;base64,[A-Za-z0-9+/=]*"), "");
  EXPECT_EQ(text_only.find("nan"), std::string::npos);
  EXPECT_LT(text_only.size(), 40000u);
}

TEST_F(EvalNodes, ReportWithMetricsOnly) {
  const RunResult res = rt.run(graph({4, 2}, {}, false));
  ASSERT_TRUE(res.ok()) << res.find("report")->error;
  const Artifact a = rt.output(res, "report", "report");
  const auto j = eval::sorted_json::parse(read_file(a.file("report.json")));
  EXPECT_EQ(j.at("views"), eval::sorted_json(test::kHeldOut));  // from the metrics' frames
  EXPECT_EQ(j.at("scene"), "eval test scene");                  // recorded by the metrics node
  EXPECT_FALSE(j.contains("label_proportions"));
  EXPECT_NEAR(j.at("speedup").at("selective_over_swarp").get<double>(), 4.0, 1e-12);
  EXPECT_FALSE(j.at("speedup").contains("selective_ms_over_fplan_ms"));
  const std::string html = read_file(a.file("report.html"));
  EXPECT_EQ(html.find("id=\"label-proportions\""), std::string::npos);
  EXPECT_EQ(count(html, "class=\"strip\""), 3u);
  EXPECT_EQ(count(html, "src=\"data:image/png;base64,"), 6u);  // heat maps only
}

TEST_F(EvalNodes, RenderFrameWithoutReferenceCameraFails) {
  const RunResult res = rt.run(graph({4}, {}, false, {{"rename_frame", "view_77"}}), {"m_selective"});
  ASSERT_FALSE(res.ok());
  const std::string& e = res.find("m_selective")->error;
  EXPECT_NE(e.find("input 'renders' frame 'view_77'"), std::string::npos) << e;
  EXPECT_NE(e.find("input 'reference'"), std::string::npos) << e;
}

TEST_F(EvalNodes, MetricsAndRendersCountMismatchFails) {
  const RunResult res = rt.run(graph({0, 1, 2}, {0, 1}));
  ASSERT_FALSE(res.ok());
  const std::string& e = res.find("report")->error;
  EXPECT_NE(e.find("input 'renders' has 2 links but input 'metrics' has 3"), std::string::npos) << e;
}

TEST_F(EvalNodes, RendersInAnotherOrderThanMetricsFail) {
  const RunResult res = rt.run(graph({0, 2}, {2, 0}));
  ASSERT_FALSE(res.ok());
  const std::string& e = res.find("report")->error;
  EXPECT_NE(e.find("input 'renders' #1 is a SWARP run but input 'metrics' #1 is FPLAN"), std::string::npos) << e;
}

TEST_F(EvalNodes, HeldOutViewWithoutTruthFails) {
  const RunResult res = rt.run(graph({0}, {}, false, {{"drop_truth", "view_05"}}), {"m_fplan"});
  ASSERT_FALSE(res.ok());
  const std::string& e = res.find("m_fplan")->error;
  EXPECT_NE(e.find("frame 'view_05' has no view of that name in input 'truth'"), std::string::npos) << e;
}

TEST_F(EvalNodes, RunWithoutCoverageHasNoMaskedValuesAndNoNaN) {
  const RunResult res = rt.run(graph({4, 0}, {4, 0}, true, {{"uncovered", true}}));
  ASSERT_TRUE(res.ok()) << res.find("report")->error;
  const data::Metrics m = data::read_metrics(rt.output(res, "m_selective", "metrics"));
  EXPECT_EQ(*m.get("coverage"), 0.0);
  EXPECT_EQ(*m.get("masked_empty_frames"), 3.0);
  EXPECT_FALSE(m.get("psnr_masked").has_value());
  EXPECT_FALSE(m.get("ssim_masked").has_value());
  EXPECT_TRUE(m.get("psnr").has_value());
  EXPECT_TRUE(m.find_table("per_frame")->rows.at(0).at(4).is_null());
  const auto j = eval::sorted_json::parse(read_file(rt.output(res, "report", "report").file("report.json")));
  EXPECT_TRUE(j["methods"]["Selective"]["psnr_masked"].is_null());
  EXPECT_NEAR(j["methods"]["FPLAN"]["psnr_masked"].get<double>(), offset_db(12), 1e-9);
}

// The photo protocol through the runtime: view_01 (x = 0.1) lies before the
// training cameras (0.15 .. 0.35), view_05 and view_09 between them.
TEST_F(EvalNodes, TrainingViewsGroupTheHeldOutViewsAndCountWhoSeesThem) {
  link_training = true;
  const RunResult res = rt.run(full_graph());
  ASSERT_TRUE(res.ok()) << res.find("report")->error << res.find("m_swarp")->error;
  const Artifact a = rt.output(res, "m_fplan", "metrics");
  const data::Metrics m = data::read_metrics(a);
  EXPECT_EQ(a.meta().at("interpolated"), json({"view_05", "view_09"}));
  EXPECT_EQ(a.meta().at("extrapolated"), json({"view_01"}));
  EXPECT_EQ(a.meta().at("training_depth"), "points");
  EXPECT_EQ(*m.get("frames_interpolated"), 2.0);
  EXPECT_EQ(*m.get("frames_extrapolated"), 1.0);
  for (const char* k : {"psnr_interpolated", "psnr_extrapolated", "psnr_color_fit_interpolated",
                        "psnr_color_fit_extrapolated", "seen2_share", "psnr_seen2", "psnr_seen2_color_fit"})
    EXPECT_TRUE(m.get(k).has_value()) << k;
  // Render = reference + 12 on covered pixels: the fit takes the offset away there.
  EXPECT_EQ(*m.get("psnr_masked_color_fit"), image::kPsnrCapDb);
  EXPECT_GT(*m.get("psnr_color_fit"), *m.get("psnr"));
  EXPECT_EQ(*m.get("color_fit_identity_frames"), 0.0);
  const data::MetricsTable* fits = m.find_table("color_fit");
  ASSERT_NE(fits, nullptr);
  ASSERT_EQ(fits->rows.size(), 3u);
  EXPECT_EQ(fits->rows[0][test::column_index(*fits, "status")], "fitted");
  EXPECT_NEAR(fits->rows[0][test::column_index(*fits, "gain_g")].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(fits->rows[0][test::column_index(*fits, "offset_r")].get<double>(), -12.0, 1e-7);

  const data::MetricsTable& t = *m.find_table("per_frame");
  EXPECT_EQ(t.columns.back(), "error_map");
  EXPECT_EQ(t.rows[0][test::column_index(t, "view_class")], "extrapolated");
  EXPECT_EQ(t.rows[1][test::column_index(t, "view_class")], "interpolated");
  EXPECT_EQ(t.rows[0][test::column_index(t, "seen_geometry")], "truth");
  for (const auto& row : t.rows) {
    const double seen2 = row[test::column_index(t, "seen2_share")].get<double>();
    // The plane fills every frame; only the image borders lack a second view.
    EXPECT_GT(seen2, 0.9);
    EXPECT_LE(seen2, 1.0);
    EXPECT_EQ(row[test::column_index(t, "geometry_share")].get<double>(), 1.0);
    const cv::Mat seen =
        cv::imread(a.file(row[test::column_index(t, "seen_map")].get<std::string>()).string(), cv::IMREAD_COLOR);
    EXPECT_EQ(seen.size(), cv::Size(test::kW, test::kH));
  }

  const auto j = eval::sorted_json::parse(read_file(rt.output(res, "report", "report").file("report.json")));
  EXPECT_EQ(j.at("views_interpolated"), eval::sorted_json({"view_05", "view_09"}));
  EXPECT_EQ(j.at("views_extrapolated"), eval::sorted_json({"view_01"}));
  for (const char* k : {"psnr_interpolated", "psnr_extrapolated", "psnr_color_fit_interpolated",
                        "psnr_color_fit_extrapolated", "seen2_share", "psnr_seen2"})
    EXPECT_TRUE(j["methods"]["Selective"].at(k).is_number()) << k;
  const std::string html = read_file(rt.output(res, "report", "report").file("report.html"));
  EXPECT_NE(html.find("id=\"view-groups\""), std::string::npos);
  EXPECT_NE(html.find("view_01 (extrapolated)"), std::string::npos);
  EXPECT_NE(html.find("view_05 (interpolated)"), std::string::npos);
}

TEST_F(EvalNodes, DegenerateTrainingLayoutsExtrapolateEveryView) {
  link_training = true;
  for (const json& p : {json{{"training_views", 1}}, json{{"coincident_training", true}}}) {
    SCOPED_TRACE(p.dump());
    const RunResult res = rt.run(graph({0}, {}, false, p), {"m_fplan"});
    ASSERT_TRUE(res.ok()) << res.find("m_fplan")->error;
    const Artifact a = rt.output(res, "m_fplan", "metrics");
    const data::Metrics m = data::read_metrics(a);
    EXPECT_EQ(a.meta().at("interpolated"), json::array());
    EXPECT_EQ(a.meta().at("extrapolated"), json(test::kHeldOut));
    EXPECT_FALSE(m.get("psnr_interpolated").has_value());
    EXPECT_TRUE(m.get("psnr_extrapolated").has_value());
    EXPECT_TRUE(m.get("psnr_color_fit_extrapolated").has_value());
  }
}

namespace {

// A sweep folder as ibrflow sweep writes it: sweep.json and, per seed, the
// report node's report.json.
fs::path write_seed_sweep(const fs::path& dir, const std::vector<std::pair<int, double>>& seed_psnr,
                          const std::vector<std::string>& runs) {
  json configs = json::array();
  for (std::size_t i = 0; i < seed_psnr.size(); ++i) {
    const fs::path c = dir / ("00" + std::to_string(i));
    fs::create_directories(c / "report" / "report");
    const auto [seed, psnr] = seed_psnr[i];
    const json report = {
        {"methods",
         {{"PLAN", {{"psnr", psnr}, {"frame_ms_median", 10.0}}},
          {"Selective", {{"psnr", psnr + 0.1 * static_cast<double>(i)}, {"frame_ms_median", 12.0 + i}}}}},
        {"paired", {{"selective_minus_best_single_psnr", 0.1 * static_cast<double>(i)}, {"best_single", "PLAN"}}},
        {"speedup", {{"selective_over_swarp", 2.0}}},
        {"timing",
         {{"mixed", false},
          {"sources", json::array({{{"node", "plan"}, {"run_id", runs[i]}, {"host", "h"}, {"gl_renderer", "gl"}}})}}}};
    write_file_atomic(c / "report" / "report" / "report.json", report.dump());
    configs.push_back({{"index", i}, {"values", {{"seed", seed}}}, {"ok", true}, {"dir", c.string()}});
  }
  const fs::path f = dir / "sweep.json";
  write_file_atomic(f, json{{"ibrflow_sweep", 1}, {"configurations", configs}}.dump());
  return f;
}

Graph seeds_graph(const fs::path& sweep, bool allow = false) {
  Graph g;
  g.id = "seeds";
  g.nodes.push_back(node("seeds", "ibr.eval.seeds", {{"sweep", sweep.string()}, {"allow_mixed_timing", allow}}));
  return g;
}

}  // namespace

TEST_F(EvalNodes, SeedsReportGivesMeanAndStdPerMethodAndThePairedDifference) {
  const fs::path sweep = write_seed_sweep(rt.dir() / "sw", {{101, 27.0}, {102, 28.0}, {103, 29.0}}, {"r", "r", "r"});
  const RunResult r = rt.run(seeds_graph(sweep));
  ASSERT_TRUE(r.ok()) << r.find("seeds")->error;
  const json j = json::parse(read_file(rt.output(r, "seeds", "report").file("report.json")));
  EXPECT_EQ(j.at("seeds"), json({101, 102, 103}));
  const json& plan = j.at("methods").at("PLAN");
  EXPECT_DOUBLE_EQ(plan.at("psnr_mean").get<double>(), 28.0);
  EXPECT_DOUBLE_EQ(plan.at("psnr_std").get<double>(), 1.0);  // sample std of 27, 28, 29
  EXPECT_EQ(plan.at("psnr_n"), 3);
  EXPECT_NEAR(j.at("methods").at("Selective").at("psnr_mean").get<double>(), 28.1, 1e-12);
  EXPECT_NEAR(j.at("paired").at("selective_minus_best_single_psnr_mean").get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(j.at("paired").at("selective_minus_best_single_psnr_std").get<double>(), 0.1, 1e-12);
  EXPECT_EQ(j.at("timing").at("mixed"), false);
  EXPECT_EQ(j.at("per_seed").size(), 3u);
}

TEST_F(EvalNodes, SeedsReportRefusesSeedsTimedInDifferentRunsAndTooFewSeeds) {
  const fs::path mixed = write_seed_sweep(rt.dir() / "mixed", {{1, 27.0}, {2, 28.0}}, {"r1", "r2"});
  const RunResult r = rt.run(seeds_graph(mixed));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.find("seeds")->error.find("different runs"), std::string::npos) << r.find("seeds")->error;
  EXPECT_TRUE(rt.run(seeds_graph(mixed, true)).ok()) << "allowed: kept and flagged";
  const fs::path one = write_seed_sweep(rt.dir() / "one", {{1, 27.0}}, {"r"});
  const RunResult r1 = rt.run(seeds_graph(one));
  ASSERT_FALSE(r1.ok());
  EXPECT_NE(r1.find("seeds")->error.find("at least 2"), std::string::npos) << r1.find("seeds")->error;
}
