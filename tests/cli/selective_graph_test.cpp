// The shipped selective-IBR graph, headless through the CLI on the embedded
// synthetic street: held-out renders, label images and the proportions table
// are exported, the labels follow the materials as in the thesis (planes on
// facades, warps on vegetation and the car), and the renders match the
// held-out photos.
#include "cli_harness.h"

#include <algorithm>
#include <fstream>

namespace ibrflow::clitest {
namespace {

const fs::path kGraph = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "selective_ibr.json";

// materials.csv: material,superpixels,FPLAN %,PLAN %,SWARP %,none %
std::map<std::string, std::vector<double>> read_materials(const fs::path& file) {
  std::map<std::string, std::vector<double>> out;
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream s(line);
    std::string name, cell;
    std::getline(s, name, ',');
    while (std::getline(s, cell, ',')) v.push_back(std::stod(cell));
    out[name] = v;
  }
  return out;
}

TEST_F(CliTest, SelectiveGraphExportsRendersLabelImagesAndProportions) {
  const json r = run_json(quote(kGraph), "--out sel");
  EXPECT_EQ(r.at("ok"), true);
  const fs::path out = dir() / "sel";
  // Label images (Fig. 3.9) and the Table 3.1 proportions.
  const json labels = json::parse(read_text(out / "labels/labels/labels.json"));
  ASSERT_EQ(labels.at("views").size(), 12u);
  for (const auto& v : labels.at("views"))
    EXPECT_TRUE(fs::exists(out / "labels/labels" / v.at("image").get<std::string>()));
  EXPECT_TRUE(fs::exists(out / "labels/labels/proportions.csv"));
  const json& p = labels.at("proportions");
  const double planar = p.at("FPLAN").at("mean").get<double>() + p.at("PLAN").at("mean").get<double>();
  EXPECT_GT(planar, 50.0) << "the cheap methods should win most superpixels";
  EXPECT_GT(p.at("SWARP").at("mean").get<double>(), 5.0);

  const auto m = read_materials(out / "labels/labels/materials.csv");
  ASSERT_TRUE(m.count("facade") && m.count("vegetation") && m.count("car_window"));
  auto planar_of = [&](const std::string& k) { return m.at(k)[1] + m.at(k)[2]; };
  EXPECT_GT(planar_of("facade"), m.at("facade")[3]) << "facades: mostly planar";
  EXPECT_GT(m.at("vegetation")[3], planar_of("vegetation")) << "vegetation: mostly SWARP";
  EXPECT_GT(m.at("car_window")[3], planar_of("car_window")) << "car windows: mostly SWARP";

  // Held-out renders with frame times, scored against the photos.
  const json renders = json::parse(read_text(out / "render/renders/renders.json"));
  EXPECT_EQ(renders.at("method"), "Selective");
  ASSERT_EQ(renders.at("frames").size(), 4u);
  for (const auto& f : renders.at("frames"))
    EXPECT_TRUE(fs::exists(out / "render/renders" / f.at("image").get<std::string>()));
  EXPECT_GT(renders.at("timing").at("frame_ms_median").get<double>(), 0.0);
  const json metrics = json::parse(read_text(out / "metrics/metrics/metrics.json"));
  EXPECT_GT(metrics.at("values").at("psnr").get<double>(), 20.0);
  EXPECT_GT(metrics.at("values").at("coverage").get<double>(), 0.9);
}

TEST_F(CliTest, BenchmarkGraphReportsEveryMethodAndHeldOutView) {
  const fs::path graph = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "benchmark.json";
  const json r = run_json(quote(graph),
                          "--out bench --set width=128 --set height=96 --set views=16 "
                          "--set superpixels=200 --set timing_frames=2");
  EXPECT_EQ(r.at("ok"), true);
  const fs::path rep = dir() / "bench/report/report";
  const json j = json::parse(read_text(rep / "report.json"));
  EXPECT_EQ(j.at("views_held_out"), 2);  // views 4 and 12 of 16
  // Every metrics node has the training scene: each held-out view is in one group.
  EXPECT_EQ(j.at("views_interpolated").size() + j.at("views_extrapolated").size(), 2u);
  for (const char* m : {"FPLAN", "PLAN", "SWARP", "SWARP_prefactored", "ULR", "Selective"}) {
    ASSERT_TRUE(j.at("methods").contains(m)) << m;
    const json& v = j.at("methods").at(m);
    for (const char* k : {"psnr", "ssim", "coverage", "frame_ms_median", "frame_ms_p95"})
      EXPECT_TRUE(v.at(k).is_number()) << m << "." << k;
    for (const char* k : {"psnr_color_fit", "seen2_share", "psnr_seen2"})
      EXPECT_TRUE(v.at(k).is_number()) << m << "." << k;
    EXPECT_EQ(v.at("frames").size(), 2u) << m;
  }
  for (const char* t :
       {"ibr.segment.slic", "ibr.depth.samples", "ibr.depth.synthesis", "ibr.geometry.planes", "ibr.select.bayes"})
    EXPECT_GT(j.at("preprocess").at(t).at("seconds_per_view").get<double>(), 0.0) << t;
  EXPECT_GT(j.at("peak_rss_mb").get<double>(), 0.0);
  EXPECT_TRUE(j.at("speedup").contains("selective_over_swarp"));
  const std::string csv = read_text(rep / "report.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7) << csv;  // header + 6 runs
  const std::string html = read_text(rep / "report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_EQ(html.find("http://"), std::string::npos);
  for (const auto& v : j.at("views")) EXPECT_NE(html.find(v.get<std::string>()), std::string::npos);
}

// Issue 13: frame times of one table come from one run. Changing one render
// param re-renders that method only; the report must refuse to set its new
// time beside the others' cached ones, keep them flagged when allowed, and
// accept the table once every renderer is re-timed in one run.
TEST_F(CliTest, BenchmarkReportRefusesFrameTimesOfDifferentRunsUntilRetimed) {
  const fs::path graph = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "benchmark.json";
  const std::string small =
      "--set width=96 --set height=72 --set views=16 --set superpixels=120 --set timing_frames=2 ";
  const json first = run_json(quote(graph), small + "--out a");
  ASSERT_EQ(first.at("ok"), true);
  const std::string run1 = first.at("run_id").get<std::string>();
  const fs::path rep = dir() / "a/report/report";
  json j = json::parse(read_text(rep / "report.json"));
  EXPECT_EQ(j.at("timing").at("mixed"), false);
  EXPECT_EQ(j.at("timing").at("run_id"), run1);
  for (const char* m : {"FPLAN", "PLAN", "SWARP", "SWARP_prefactored", "ULR", "Selective"}) {
    const json& v = j.at("methods").at(m);
    for (const char* k : {"cpu_ms_median", "gpu_ms_median", "warp_ms_median"})
      EXPECT_TRUE(v.at(k).is_number()) << m << "." << k;
    EXPECT_GT(v.at("gpu_ms_median").get<double>(), 0.0) << m << ": GL timer queries";
  }
  EXPECT_TRUE(j.at("methods").at("SWARP_prefactored").at("prepare_ms_per_view").is_number());
  EXPECT_TRUE(j.at("paired").contains("selective_minus_best_single_psnr"));
  EXPECT_NE(j.at("tuning").get<std::string>().find("tuned on seed 1"), std::string::npos) << "says what was tuned";
  // Every producer record says where and in which run it was made.
  const fs::path swarp_dir = report_node(first, "swarp").at("outputs").at("renders").get<std::string>();
  const json renders = json::parse(read_text(swarp_dir / "manifest.json"));
  const json& p = renders.at("meta").at("producer");
  for (const char* k : {"host", "cpu_model", "run_id", "run_started", "gl_renderer"})
    EXPECT_TRUE(p.at(k).is_string() && !p.at(k).get<std::string>().empty()) << k << ": " << p.dump();
  EXPECT_EQ(p.at("timed"), true);
  const json frames = json::parse(read_text(swarp_dir / "renders.json"));
  for (const auto& f : frames.at("frames"))
    for (const char* k : {"cpu_ms", "gpu_ms", "warp_ms", "upload_ms", "submit_ms"})
      EXPECT_TRUE(f.at(k).is_number()) << k;
  const fs::path slic_dir = report_node(first, "slic").at("outputs").at("superpixels").get<std::string>();
  const json slic = json::parse(read_text(slic_dir / "manifest.json"));
  EXPECT_TRUE(slic.at("meta").at("producer").at("gl_renderer").is_null()) << "SLIC renders nothing";

  // One Selective param changed: Selective is timed in this run, the rest come from run 1.
  const std::string changed = small + "--set selective.front_trust=0.5 ";
  const json mixed = run_json(quote(graph), changed + "--out b", 3);
  EXPECT_EQ(report_node(mixed, "report").at("state"), "failed");
  const std::string why = report_node(mixed, "report").at("error").get<std::string>();
  EXPECT_NE(why.find("different runs"), std::string::npos) << why;
  EXPECT_NE(why.find(run1), std::string::npos) << why;
  EXPECT_NE(why.find("--retime"), std::string::npos) << why;
  EXPECT_TRUE(report_node(mixed, "fplan").at("cache_hit").get<bool>());

  // Allowed: the table is kept and flagged.
  const json allowed = run_json(quote(graph), changed + "--set report.allow_mixed_timing=true --out c");
  ASSERT_EQ(allowed.at("ok"), true);
  j = json::parse(read_text(dir() / "c/report/report/report.json"));
  EXPECT_EQ(j.at("timing").at("mixed"), true);
  EXPECT_NE(read_text(dir() / "c/report/report/report.html").find("do not compare"), std::string::npos);

  // Re-timed: every renderer runs again in this run, upstream stays cached.
  const json retimed = run_json(quote(graph), changed + "--retime --out d");
  ASSERT_EQ(retimed.at("ok"), true);
  for (const char* n : {"fplan", "plan", "swarp", "swarp_pre", "ulr", "selective", "report"})
    EXPECT_FALSE(report_node(retimed, n).at("cache_hit").get<bool>()) << n;
  for (const char* n : {"street", "slic", "samples", "synthesis", "planes", "labels"})
    EXPECT_TRUE(report_node(retimed, n).at("cache_hit").get<bool>()) << n;
  j = json::parse(read_text(dir() / "d/report/report/report.json"));
  EXPECT_EQ(j.at("timing").at("mixed"), false);
  EXPECT_EQ(j.at("timing").at("run_id"), retimed.at("run_id"));
  // A second --retime in a new run re-times again; without it everything is cached.
  const json cached = run_json(quote(graph), changed + "--out e");
  EXPECT_TRUE(node_ids(cached, false).empty());
}

// Evaluation seeds: a sweep of the benchmark over seeds, then one report of
// their means and spreads (graphs/benchmark_seeds.json).
TEST_F(CliTest, BenchmarkOverSeedsGivesOneReportOfMeansAndSpreads) {
  const fs::path graph = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "benchmark.json";
  const Result sw = cli("sweep " + quote(graph) + " --cache " + quote(cache()) +
                        " --out sw --retime --sweep seed=101,102 --set width=96 --set height=72 --set views=16 "
                        "--set superpixels=120 --set timing_frames=2");
  ASSERT_EQ(sw.code, 0) << sw.err;
  const json r = run_json(quote(fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "benchmark_seeds.json"),
                          "--out agg --set sweep=" + quote(dir() / "sw" / "sweep.json"));
  ASSERT_EQ(r.at("ok"), true);
  const json j = json::parse(read_text(dir() / "agg/seeds/report/report.json"));
  EXPECT_EQ(j.at("seeds"), json({101, 102}));
  for (const char* m : {"FPLAN", "PLAN", "SWARP", "SWARP_prefactored", "ULR", "Selective"})
    for (const char* k : {"psnr_mean", "psnr_std", "frame_ms_median_mean", "cpu_ms_median_mean", "gpu_ms_median_mean"})
      EXPECT_TRUE(j.at("methods").at(m).at(k).is_number()) << m << "." << k;
  EXPECT_TRUE(j.at("paired").at("selective_minus_best_single_psnr_std").is_number());
  EXPECT_EQ(j.at("timing").at("mixed"), false) << "one sweep, one run";
  EXPECT_NE(j.at("tuning").get<std::string>().find("seed 1"), std::string::npos);
}

}  // namespace
}  // namespace ibrflow::clitest
