// The report's plain functions on constructed run summaries.
#include "ibrflow/eval/report.h"

#include "ibrflow/node.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <set>

using namespace ibrflow::eval;

namespace {

RunSummary run(const std::string& method, const std::string& solver, double ms, double psnr) {
  RunSummary r;
  r.method = method;
  r.solver = solver;
  r.name = run_name(method, solver);
  r.values = {{"frame_ms_median", ms}, {"frame_ms_p95", ms}, {"psnr", psnr}, {"ssim", 0.9}};
  r.frames = {"a", "b"};
  return r;
}

}  // namespace

TEST(Report, RunNames) {
  EXPECT_EQ(run_name("SWARP", "prefactored"), "SWARP_prefactored");
  EXPECT_EQ(run_name("SWARP", "per_frame"), "SWARP");
  EXPECT_EQ(run_name("Selective", "prefactored"), "Selective_prefactored");
  EXPECT_EQ(run_name("Selective", "per_frame"), "Selective");
  EXPECT_EQ(run_name("FPLAN", ""), "FPLAN");
  std::vector<RunSummary> runs = {run("ULR", "", 1, 20), run("ULR", "", 2, 21), run("PLAN", "", 1, 1),
                                  run("ULR", "", 3, 22)};
  make_names_unique(runs);
  EXPECT_EQ(runs[0].name, "ULR");
  EXPECT_EQ(runs[1].name, "ULR#2");
  EXPECT_EQ(runs[2].name, "PLAN");
  EXPECT_EQ(runs[3].name, "ULR#3");
}

TEST(Report, FpsAndSpeedupsGuardMissingAndZeroTimes) {
  RunSummary z = run("SWARP", "per_frame", 0, 30);
  EXPECT_FALSE(z.fps().has_value());
  EXPECT_DOUBLE_EQ(*run("FPLAN", "", 4, 20).fps(), 250.0);
  // SWARP at 0 ms: no ratio rather than inf.
  EXPECT_TRUE(speedups({z, run("Selective", "per_frame", 5, 30)}).empty());
  const auto s = speedups({run("SWARP", "per_frame", 20, 30), run("Selective", "per_frame", 5, 30)});
  EXPECT_DOUBLE_EQ(s.at("selective_over_swarp").get<double>(), 4.0);
  EXPECT_FALSE(s.contains("selective_ms_over_fplan_ms"));
  EXPECT_TRUE(speedups({}).empty());
}

TEST(Report, ParetoMarksAndMissingValuesStayOff) {
  std::vector<RunSummary> runs = {run("FPLAN", "", 2, 20), run("PLAN", "", 3, 19), run("SWARP", "per_frame", 20, 30)};
  runs.push_back(run("ULR", "", 1, 50));
  runs.back().values.erase("psnr");  // no PSNR: not on the front, dominates nothing
  mark_pareto_front(runs);
  EXPECT_TRUE(runs[0].on_front);
  EXPECT_FALSE(runs[1].on_front);
  EXPECT_TRUE(runs[2].on_front);
  EXPECT_FALSE(runs[3].on_front);
  const std::string svg = scatter_svg(runs);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(std::string::npos, svg.find("nan"));
  EXPECT_EQ(svg.find("ULR"), std::string::npos);  // not plotted
  EXPECT_NE(svg.find("<polyline class=\"frontline\""), std::string::npos);
}

TEST(Report, ScatterOfOneOrNoPointHasFiniteAxes) {
  const std::string one = scatter_svg({run("FPLAN", "", 2, 20)});
  EXPECT_EQ(one.find("nan"), std::string::npos);
  EXPECT_EQ(one.find("inf"), std::string::npos);
  EXPECT_NE(one.find("<circle"), std::string::npos);
  const std::string none = scatter_svg({});
  EXPECT_NE(none.find("no run has both"), std::string::npos);
  EXPECT_EQ(none.find("<circle"), std::string::npos);
}

TEST(Report, ScatterTicksOfANarrowRangeDiffer) {
  const std::string svg = scatter_svg({run("FPLAN", "", 2, 30.00), run("SWARP", "per_frame", 20, 30.01)});
  std::set<std::string> ticks;
  const std::string key = "text-anchor=\"end\">";
  for (std::size_t p = svg.find(key); p != std::string::npos; p = svg.find(key, p + 1)) {
    const std::size_t b = p + key.size();
    const std::string t = svg.substr(b, svg.find('<', b) - b);
    if (t != "SWARP") ticks.insert(t);  // the right-hand point's name is end-anchored too
  }
  EXPECT_EQ(ticks.size(), 5u) << svg;
}

TEST(Report, JsonCsvAndHtmlOfConstructedData) {
  ReportData d;
  d.scene = "street <1>";
  d.views = {"a", "b"};
  d.runs = {run("FPLAN", "", 2, 20), run("SWARP", "prefactored", 10, 28)};
  d.runs[1].values.erase("ssim");
  d.runs[1].name = "SWARP_prefactored";
  mark_pareto_front(d.runs);
  const auto j = report_json(d, 12.5);
  EXPECT_EQ(j.at("views_held_out"), 2);
  EXPECT_TRUE(j.at("methods").at("SWARP_prefactored").at("ssim").is_null());  // present, null
  EXPECT_EQ(j.at("methods").at("SWARP_prefactored").at("solver"), "prefactored");
  EXPECT_EQ(j.at("peak_rss_mb"), 12.5);
  EXPECT_TRUE(j.at("speedup").empty());
  EXPECT_TRUE(j.at("tuning").is_null()) << "not said unless the graph says it";
  const std::string csv = report_csv(d);
  EXPECT_EQ(csv,
            "name,method,solver,psnr,ssim,psnr_masked,ssim_masked,coverage,frame_ms_median,frame_ms_p95,"
            "cpu_ms_median,warp_ms_median,gpu_ms_median,prepare_ms_per_view,fps,pareto\n"
            "FPLAN,FPLAN,,20,0.9,,,,2,2,,,,,500,1\n"
            "SWARP_prefactored,SWARP,prefactored,28,,,,,10,10,,,,,100,1\n");
  const std::string html = report_html(d, {});
  EXPECT_NE(html.find("street &lt;1&gt;"), std::string::npos);  // escaped
  EXPECT_EQ(html.find("street <1>"), std::string::npos);
  EXPECT_NE(html.find("ground truth (no image)"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
}

TEST(Report, PreprocessTimesComeFromProducerRecordsPerTrainingView) {
  ibrflow::test::TempDir t;
  ibrflow::ArtifactWriter w(t / "planes", ibrflow::DataType::Planes);
  w.write_text("x.txt", "x");
  w.meta()["producer"] = {
      {"node", "planes"}, {"type", "ibr.geometry.planes"}, {"wall_s", 2.0}, {"cpu_s", 3.0}, {"peak_rss_mb", 512.0}};
  const ibrflow::Artifact a = w.finish();
  ibrflow::ArtifactWriter bare(t / "bare", ibrflow::DataType::Planes);
  bare.write_text("x.txt", "x");
  const ibrflow::Artifact b = bare.finish();
  ReportData d;
  add_preprocess(d, a, 4);
  add_preprocess(d, b, 4);  // no producer record: skipped
  ASSERT_EQ(d.preprocess.size(), 1u);
  EXPECT_DOUBLE_EQ(d.preprocess["ibr.geometry.planes"]["seconds_per_view"].get<double>(), 0.5);
  EXPECT_EQ(d.preprocess["ibr.geometry.planes"]["node"], "planes");
  EXPECT_DOUBLE_EQ(d.producers_peak_rss_mb, 512.0);
  const auto j = report_json(d, 100.0);
  EXPECT_DOUBLE_EQ(j["peak_rss_mb"].get<double>(), 512.0);
  EXPECT_DOUBLE_EQ(j["preprocess"]["ibr.geometry.planes"]["seconds"].get<double>(), 2.0);
  ReportData z;
  add_preprocess(z, a, 0);  // unknown view count: per view = total, not a division by zero
  EXPECT_DOUBLE_EQ(z.preprocess["ibr.geometry.planes"]["seconds_per_view"].get<double>(), 2.0);
}
