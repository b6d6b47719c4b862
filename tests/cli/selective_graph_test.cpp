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

}  // namespace
}  // namespace ibrflow::clitest
