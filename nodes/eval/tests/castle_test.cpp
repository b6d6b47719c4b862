// The photo protocol on real photos: graphs/benchmark_photos.json on the
// Sceaux castle capture (11 photos, COLMAP model; shared test data, skipped when absent),
// every 8th view held out (views 0 and 8), up to the metrics of the runs
// named by IBRFLOW_CASTLE_TARGETS (comma-separated node ids; default m_fplan)
// at 300 superpixels and one timed frame, so it stays near a minute.
// View 0 ends the capture arc (extrapolated), view 8 lies inside it.
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/graph.h"
#include "ibrflow_test/runtime.h"
#include "metrics_table.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>
#include <sstream>

using namespace ibrflow;

namespace {

const fs::path kCastle = fs::path(IBRFLOW_SHARED_DIR) / "data" / "sceaux-castle";

std::vector<std::string> targets() {
  const char* env = std::getenv("IBRFLOW_CASTLE_TARGETS");
  std::vector<std::string> out;
  std::stringstream s(env && *env ? env : "m_fplan");
  for (std::string t; std::getline(s, t, ',');)
    if (!t.empty()) out.push_back(t);
  return out;
}

void set_input(Graph& g, const std::string& name, const json& v) {
  for (auto& in : g.inputs)
    if (in.name == name) {
      in.default_value = v;
      return;
    }
  FAIL() << "graphs/benchmark_photos.json has no input '" << name << "'";
}

}  // namespace

TEST(CastlePhotoProtocol, EndOfTheArcIsExtrapolatedAndBothViewsGetRawAndColourFittedPsnr) {
  if (!fs::exists(kCastle / "sparse" / "0" / "cameras.bin"))
    GTEST_SKIP() << "castle data not found at " << kCastle << " (../shared is absent here)";
  test::Runtime rt;
  rt.registry().load_plugins({IBRFLOW_PLUGIN_DIR}, /*use_env=*/false);
  Graph g = load_graph_file(fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "benchmark_photos.json");
  set_input(g, "scene", kCastle.string());
  set_input(g, "superpixels", 300);
  set_input(g, "timing_frames", 1);
  const std::vector<std::string> ids = targets();
  const RunResult res = rt.run(g, ids);
  for (const auto& n : res.nodes) EXPECT_NE(n.state, NodeState::Failed) << n.node << ": " << n.error;
  ASSERT_TRUE(res.ok());

  const data::Scene held = data::read_scene(rt.output(res, "split", "heldout"));
  ASSERT_EQ(held.cameras.size(), 2u);
  const std::string end = held.cameras[0].name, inside = held.cameras[1].name;
  EXPECT_EQ(end, "100_7100.jpg");
  EXPECT_EQ(inside, "100_7108.jpg");
  for (const auto& id : ids) {
    SCOPED_TRACE(id);
    const Artifact a = rt.output(res, id, "metrics");
    EXPECT_EQ(a.meta().at("extrapolated"), json({end}));
    EXPECT_EQ(a.meta().at("interpolated"), json({inside}));
    const data::Metrics m = data::read_metrics(a);
    const data::MetricsTable& t = *m.find_table("per_frame");
    ASSERT_EQ(t.rows.size(), 2u);
    for (const auto& row : t.rows) {
      auto at = [&](const char* k) -> const json& { return row[test::column_index(t, k)]; };
      const std::string name = at("name").get<std::string>();
      for (const char* k : {"psnr", "psnr_color_fit", "psnr_masked", "psnr_masked_color_fit", "seen2_share"})
        ASSERT_TRUE(at(k).is_number()) << name << " " << k;
      const double seen2 = at("seen2_share").get<double>();
      EXPECT_GT(seen2, 0.0);
      EXPECT_LE(seen2, 1.0);
      // Least squares over the covered pixels never does worse there than the identity.
      EXPECT_GE(at("psnr_masked_color_fit").get<double>(), at("psnr_masked").get<double>() - 0.1);
      std::cout << id << " " << name << " (" << at("view_class").get<std::string>() << "): PSNR " << at("psnr")
                << " dB, colour-fit " << at("psnr_color_fit") << " dB; masked " << at("psnr_masked") << " / "
                << at("psnr_masked_color_fit") << " dB; seen2_share " << seen2 << ", psnr_seen2 " << at("psnr_seen2")
                << " / " << at("psnr_seen2_color_fit") << " dB\n";
      for (const char* k : {"psnr", "psnr_color_fit", "seen2_share"})
        ::testing::Test::RecordProperty(id + "." + name + "." + k, at(k).dump());
    }
    for (const char* k : {"psnr_interpolated", "psnr_extrapolated", "psnr_color_fit_interpolated",
                          "psnr_color_fit_extrapolated", "seen2_share"})
      EXPECT_TRUE(m.get(k).has_value()) << k;
  }
}
