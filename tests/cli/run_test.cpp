// `ibrflow run`: caching, overrides, targets, export and node failures.
#include "cli_harness.h"

namespace ibrflow::clitest {
namespace {

using ::testing::HasSubstr;
using Ids = std::set<std::string>;

class Run : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    write("g.json", kFiveNodes);
  }
};

TEST_F(Run, SecondRunIsAllCacheHits) {
  const json first = run_json("g.json");
  EXPECT_EQ(first.at("ok"), true);
  EXPECT_EQ(node_ids(first, false), (Ids{"a", "b", "c", "d", "e"}));
  for (const auto& n : first.at("nodes")) EXPECT_EQ(n.at("state"), "done");
  // 1 + 2 + 3 + bias 0.5
  EXPECT_EQ(json::parse(read_text(dir() / "out/five/e/out/value.json")).at("value"), 6.5);

  const json second = run_json("g.json");
  ASSERT_FALSE(second.at("nodes").empty());
  EXPECT_TRUE(node_ids(second, false).empty()) << second.dump(2);
  for (const auto& n : second.at("nodes")) EXPECT_EQ(n.at("state"), "cached");
}

TEST_F(Run, ProgressIsPlainLinesWithoutATerminal) {
  const Result r = cli("run g.json --cache " + quote(cache()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("start     d (test.add)\n"));
  EXPECT_THAT(r.err, HasSubstr("100%      d  added\n"));
  EXPECT_THAT(r.err, ::testing::ContainsRegex("done      d +miss  wall [0-9.]+ s  cpu [0-9.]+ s  peak [0-9.]+ MB"));
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  EXPECT_THAT(r.err, HasSubstr("outputs: " + (dir() / "out/five").string()));
  EXPECT_TRUE(r.out.empty()) << "human output goes to stderr";
}

TEST_F(Run, ProgressIsOneStatusLineOnATerminal) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no `script` to fake a tty";
  write("w.json", R"({"ibrflow_graph": 1, "id": "w",
    "nodes": {"w": {"type": "test.wait", "params": {"seconds": 0.3}}}})");
  const std::string inner = std::string(IBRFLOW_CLI_BIN) + " --plugin-dir " + IBRFLOW_TEST_PLUGIN_DIR +
                            " run w.json --cache " + cache().string();
  const Result r = cli_shell("script -qec " + quote(inner) + " /dev/null");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("\r\033[Krunning: w 0%"));
  EXPECT_THAT(r.out, HasSubstr("done      w"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("start     w")));
}

TEST_F(Run, SetRecomputesExactlyThatNodeAndDownstream) {
  run_json("g.json");
  const json r = run_json("g.json", "--set c.value=5");
  EXPECT_EQ(node_ids(r, false), (Ids{"c", "e"}));
  EXPECT_EQ(json::parse(read_text(dir() / "out/five/e/out/value.json")).at("value"), 8.5);
  // A param left out of the cache key changes nothing.
  EXPECT_TRUE(node_ids(run_json("g.json", "--set c.value=5 --set c.verbosity=2"), false).empty());
}

TEST_F(Run, ToRunsOnlyTheNodesAncestors) {
  const json r = run_json("g.json", "--to d");
  EXPECT_EQ(node_ids(r), (Ids{"a", "b", "d"}));
  EXPECT_TRUE(fs::exists(dir() / "out/five/d/out/manifest.json"));
  EXPECT_FALSE(fs::exists(dir() / "out/five/e"));

  const Result bad = cli("run g.json --cache " + quote(cache()) + " --to ghost");
  EXPECT_EQ(bad.code, 1);
  EXPECT_THAT(bad.err, HasSubstr("--to 'ghost': graph 'five' has no node 'ghost'"));
}

TEST_F(Run, ForceRecomputesTheForcedTarget) {
  run_json("g.json");
  const json r = run_json("g.json", "--force e");
  EXPECT_EQ(report_node(r, "e").at("state"), "done");
  EXPECT_EQ(node_ids(r, false), (Ids{"e"}));
  EXPECT_EQ(node_ids(r, true), (Ids{"c", "d"}));

  const json to = run_json("g.json", "--to d --force d");
  EXPECT_EQ(node_ids(to, false), (Ids{"d"}));
  EXPECT_EQ(cli("run g.json --cache " + quote(cache()) + " --force ghost").code, 1);
}

// --force reaches past a cached target: the forced node and what it feeds
// recompute.
TEST_F(Run, ForceRecomputesAnAncestorOfACachedTarget) {
  run_json("g.json");
  const json r = run_json("g.json", "--force d");
  EXPECT_EQ(report_node(r, "d").at("state"), "done");
  EXPECT_EQ(report_node(r, "e").at("state"), "done");
}

TEST_F(Run, ExportsOutputsAndReports) {
  const Result r = cli("run g.json --cache " + quote(cache()) + " --report rep/r.json");
  EXPECT_EQ(r.code, 1) << "the --report folder does not exist yet";
  EXPECT_THAT(r.err, HasSubstr("rep/r.json"));
  fs::create_directories(dir() / "rep");
  const json j = run_json("g.json", "--report rep/r.json");
  const fs::path out = dir() / "out/five";  // default: ./out/<graph id>
  EXPECT_TRUE(fs::exists(out / "e/out/manifest.json"));
  EXPECT_TRUE(fs::exists(out / "e/out/value.json"));
  EXPECT_FALSE(fs::exists(out / "d")) << "only sinks are exported by default";
  EXPECT_EQ(json::parse(read_text(out / "run_report.json")), j);
  EXPECT_EQ(json::parse(read_text(dir() / "rep/r.json")), j);
  EXPECT_EQ(j.at("exported").at("e").at("out"), (out / "e/out").string());

  // A second export replaces the folder whole and leaves no temp folders behind.
  fs::remove(out / "e/out/value.json");
  run_json("g.json", "--set c.value=10");
  EXPECT_EQ(json::parse(read_text(out / "e/out/value.json")).at("value"), 13.5);
  for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().filename().string().front(), '.') << e.path();

  run_json("g.json", "--out elsewhere");
  EXPECT_TRUE(fs::exists(dir() / "elsewhere/e/out/manifest.json"));
  EXPECT_TRUE(fs::exists(dir() / "elsewhere/run_report.json"));
}

TEST_F(Run, GraphExportsAddIntermediateNodesToTheSinks) {
  json g = json::parse(kFiveNodes);
  g["exports"] = {"d"};
  write("x.json", g.dump(2));
  const json j = run_json("x.json");
  const fs::path out = dir() / "out/five";
  EXPECT_TRUE(fs::exists(out / "d/out/manifest.json"));
  EXPECT_TRUE(fs::exists(out / "e/out/manifest.json"));
  EXPECT_FALSE(fs::exists(out / "c"));
  EXPECT_TRUE(j.at("exported").contains("d"));
}

TEST_F(Run, DefaultCacheAndOutputFolders) {
  write("noid.json", R"({"ibrflow_graph": 1, "nodes": {"k": {"type": "test.const"}}})");
  const Result r = cli("run noid.json", "IBRFLOW_CACHE=" + quote(dir() / "envcache"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir() / "out/noid/k/out/manifest.json")) << "out/<file stem>";
  EXPECT_TRUE(fs::is_directory(dir() / "envcache/test.const"));
  EXPECT_THAT(r.err, HasSubstr("outputs: " + (dir() / "out/noid").string()));

  const Result xdg = cli("run noid.json --out o2", "HOME=/nonexistent XDG_CACHE_HOME=" + quote(dir() / "xdg"));
  ASSERT_EQ(xdg.code, 0) << xdg.err;
  EXPECT_TRUE(fs::is_directory(dir() / "xdg/ibrflow/test.const"));
}

TEST_F(Run, InvalidGraphExits2WithDiagnostics) {
  write("bad.json", R"({"ibrflow_graph": 1, "nodes": {"s": {"type": "test.add"}}})");
  const Result r = cli("run bad.json --json --cache " + quote(cache()));
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("node 's': required input 'a'"));
  // No run report for a run that never started, but --json still gets one
  // JSON object saying why (scripts parse stdout whatever the exit code).
  const json j = r.out_json();
  EXPECT_FALSE(j.contains("ibrflow_run_report")) << r.out;
  EXPECT_EQ(j.value("ok", true), false);
  EXPECT_EQ(j.value("exit", 0), 2);
  EXPECT_THAT(j.at("diagnostics").dump(), HasSubstr("required input 'a'"));
}

TEST_F(Run, MissingGraphInputOrInputFileExits1) {
  write("in.json", R"({"ibrflow_graph": 1, "id": "inp", "inputs": {"src": {"kind": "path"}},
    "nodes": {"f": {"type": "test.file", "params": {"path": {"input": "src"}}}}})");
  const Result unset = cli("run in.json --cache " + quote(cache()));
  EXPECT_EQ(unset.code, 1);
  EXPECT_THAT(unset.err, HasSubstr("graph input 'src' has no value; set it with --set src="));
  const Result missing = cli("run in.json --set src=nothere.txt --cache " + quote(cache()));
  EXPECT_EQ(missing.code, 1);
  EXPECT_THAT(missing.err, HasSubstr("nothere.txt"));
  write("data.txt", "12345");
  run_json("in.json", "--set src=data.txt");
  EXPECT_EQ(json::parse(read_text(dir() / "out/inp/f/out/value.json")).at("value"), 5);
}

TEST_F(Run, FailingNodeExits3AndIndependentBranchIsCached) {
  write("f.json", R"({"ibrflow_graph": 1, "id": "fails",
    "nodes": {"a": {"type": "test.const"},
              "f": {"type": "test.fail", "params": {"message": "kaputt"}},
              "g": {"type": "test.add"},
              "x": {"type": "test.const", "params": {"value": 4}},
              "y": {"type": "test.add"}},
    "links": ["a.out -> f.in", "f.out -> g.a", "x.out -> y.a"]})");
  const Result r = cli("run f.json --json --cache " + quote(cache()));
  EXPECT_EQ(r.code, 3) << r.err;
  const json j = r.out_json();
  EXPECT_EQ(j.at("ok"), false);
  const json& f = report_node(j, "f");
  EXPECT_EQ(f.at("state"), "failed");
  EXPECT_THAT(f.at("error").get<std::string>(), HasSubstr("node 'f' (test.fail): kaputt"));
  EXPECT_EQ(report_node(j, "g").at("state"), "skipped");
  EXPECT_EQ(report_node(j, "y").at("state"), "done");
  EXPECT_THAT(r.err, HasSubstr("graph 'fails', node 'f' (test.fail): kaputt"));
  EXPECT_TRUE(fs::exists(dir() / "out/fails/y/out/manifest.json"));
  EXPECT_FALSE(fs::exists(dir() / "out/fails/g"));

  const json again = run_json("f.json", "", 3);
  EXPECT_EQ(report_node(again, "y").at("cache_hit"), true);
  EXPECT_EQ(report_node(again, "y").at("state"), "cached");
  EXPECT_EQ(report_node(again, "f").at("state"), "failed");
}

}  // namespace
}  // namespace ibrflow::clitest
