// Every graph in graphs/ loads, validates against the plugins of this build,
// and is byte-identical to what serialize_graph writes, so saving a graph
// from the editor or the CLI never produces a spurious diff. The demo runs.
#include "ibrflow/data/image_set.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/validate.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace ibrflow;

namespace {

const fs::path kGraphDir = fs::path(IBRFLOW_SOURCE_DIR) / "graphs";

std::vector<fs::path> graph_files() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kGraphDir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// All plugins built into this build tree, not the environment's.
void load_built_plugins(Registry& r) {
  r.load_plugins({IBRFLOW_PLUGIN_DIR}, /*use_env=*/false);
  for (const auto& p : r.plugins()) EXPECT_EQ(p.state, PluginState::Loaded) << p.file << ": " << p.error;
}

}  // namespace

TEST(Graphs, TheDemoIsThere) {
  const auto files = graph_files();
  EXPECT_NE(std::find(files.begin(), files.end(), kGraphDir / "demo.json"), files.end());
}

TEST(Graphs, EveryGraphIsInCanonicalForm) {
  for (const auto& f : graph_files()) {
    SCOPED_TRACE(f.string());
    const std::string text = read_file(f);
    const Graph g = load_graph_file(f);
    EXPECT_EQ(serialize_graph(g), text)
        << "re-save it with ibrflow::save_graph_file (2-space indent, type/version/params order, "
           "trailing newline)";
  }
}

TEST(Graphs, EveryGraphValidatesWithoutDiagnostics) {
  Registry reg;
  load_built_plugins(reg);
  for (const auto& f : graph_files()) {
    SCOPED_TRACE(f.string());
    Graph g = load_graph_file(f);
    EXPECT_FALSE(g.id.empty());
    EXPECT_FALSE(g.doc.empty());
    const Validation v = validate_graph(g, reg);
    // A graph for the user's own data (benchmark_photos.json) may leave its
    // input path unset; nothing else may be reported.
    for (const auto& d : v.diagnostics)
      EXPECT_TRUE(d.level == Diagnostic::Level::Warning &&
                  d.message.find("has no value; set it with --set") != std::string::npos)
          << v.summary() << reg.describe_sources();
    for (const auto& n : g.nodes)
      EXPECT_TRUE(g.ui.contains(n.id) && g.ui[n.id].contains("pos"))
          << "node '" << n.id << "' has no position in the 'ui' block";
  }
}

TEST(Graphs, DemoRunsAndBlurCostsQuality) {
  test::Runtime rt;
  load_built_plugins(rt.registry());
  const Graph g = load_graph_file(kGraphDir / "demo.json");
  const RunResult r = rt.run(g);
  for (const auto& n : r.nodes) EXPECT_TRUE(n.state == NodeState::Done) << n.node << ": " << n.error;
  ASSERT_TRUE(r.ok());
  const auto light = data::read_metrics(rt.output(r, "metrics_light", "metrics"));
  const auto heavy = data::read_metrics(rt.output(r, "metrics_heavy", "metrics"));
  EXPECT_GT(*light.get("psnr_db"), *heavy.get("psnr_db"));
  EXPECT_GT(*light.get("ssim"), *heavy.get("ssim"));
  EXPECT_EQ(*light.get("count"), 8.0);
  EXPECT_EQ(data::read_image_set_info(rt.output(r, "thumbs", "images")).width, 160);
}
