// A graph the project ships, run headless through the CLI with the plugins
// built beside the binary: the second run is all cache hits, and changing one
// param recomputes exactly that node and its downstream.
#include "cli_harness.h"

namespace ibrflow::clitest {
namespace {

const fs::path kDemo = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "demo.json";

using Ids = std::set<std::string>;

TEST_F(CliTest, ShippedDemoGraphIsCachedAndInvalidatesOnlyDownstream) {
  const std::string g = quote(kDemo);
  const json first = run_json(g, "--set width=96");
  EXPECT_EQ(node_ids(first, false),
            (Ids{"street", "blur_light", "blur_heavy", "metrics_light", "metrics_heavy", "thumbs"}));
  const json second = run_json(g, "--set width=96");
  EXPECT_TRUE(node_ids(second, false).empty()) << second.dump(2);
  EXPECT_EQ(node_ids(second, true), (Ids{"metrics_light", "metrics_heavy", "thumbs"}))
      << "a cached sink needs nothing upstream";
  const json changed = run_json(g, "--set width=96 --set blur_heavy.sigma=6");
  EXPECT_EQ(node_ids(changed, false), (Ids{"blur_heavy", "metrics_heavy"}));
  EXPECT_EQ(node_ids(changed, true), (Ids{"street", "metrics_light", "thumbs"}));
}

}  // namespace
}  // namespace ibrflow::clitest
