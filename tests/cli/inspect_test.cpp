// nodes, describe, validate, and the global options.
#include "cli_harness.h"

namespace ibrflow::clitest {
namespace {

using ::testing::ContainsRegex;
using ::testing::HasSubstr;
using ::testing::Not;

class Inspect : public CliTest {};

const json* find_by(const json& list, const char* field, const std::string& value) {
  for (const auto& x : list)
    if (x.at(field) == value) return &x;
  return nullptr;
}

TEST_F(Inspect, HelpListsExitCodesAndVersionPrints) {
  const Result help = cli("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_THAT(help.out, HasSubstr("Exit codes:"));
  EXPECT_THAT(help.out, HasSubstr("5  the cache is locked"));
  const Result v = cli("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_THAT(v.out, HasSubstr("ibrflow "));
}

TEST_F(Inspect, NoSubcommandOrUnknownOptionIsUsageError) {
  EXPECT_EQ(cli("").code, 1);
  EXPECT_EQ(cli("nodes --bogus").code, 1);
}

TEST_F(Inspect, NodesJsonListsTestAddAndLoadedPlugin) {
  const Result r = cli("nodes --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = r.out_json();
  ASSERT_TRUE(j.contains("plugins") && j.contains("searched") && j.contains("node_types"));

  const json* plugin = find_by(j["plugins"], "name", "testnodes");
  ASSERT_NE(plugin, nullptr) << j["plugins"].dump(2);
  EXPECT_EQ(plugin->at("state"), "loaded");
  EXPECT_THAT(plugin->at("file").get<std::string>(), HasSubstr("testnodes.so"));
  const auto types = plugin->at("node_types").get<std::vector<std::string>>();
  EXPECT_NE(std::find(types.begin(), types.end(), "test.add"), types.end());

  const json* add = find_by(j["node_types"], "id", "test.add");
  ASSERT_NE(add, nullptr);
  EXPECT_EQ(add->at("plugin"), "testnodes");
  EXPECT_EQ(add->at("version"), 2);
  const json* bias = find_by(add->at("params"), "name", "bias");
  ASSERT_NE(bias, nullptr);
  EXPECT_EQ(bias->at("kind"), "float");
  EXPECT_EQ(bias->at("default"), 0.0);
  EXPECT_EQ(bias->at("range"), json::array({-1e6, 1e6}));
  EXPECT_EQ(bias->at("doc"), "added to the sum");
  const json* b = find_by(add->at("inputs"), "name", "b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->at("type"), "value");
  EXPECT_EQ(b->at("required"), false);
  EXPECT_EQ(b->at("multi"), false);
  const json* in = find_by(find_by(j["node_types"], "id", "test.sum")->at("inputs"), "name", "in");
  EXPECT_EQ(in->at("multi"), true);
}

// The camera-path node ships in video.so (apart from the renderers, which
// load without video I/O), with its method-specific render params marked for
// their method.
TEST_F(Inspect, NodesJsonListsTheCameraPathNode) {
  const Result r = cli("nodes --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = r.out_json();
  const json* path = find_by(j["node_types"], "id", "ibr.render.path");
  ASSERT_NE(path, nullptr);
  EXPECT_EQ(path->at("plugin"), "video");
  for (const char* out : {"frames", "video", "report"})
    EXPECT_NE(find_by(path->at("outputs"), "name", out), nullptr) << out;
  const json* proxy = find_by(path->at("params"), "name", "proxy");
  ASSERT_NE(proxy, nullptr);
  EXPECT_EQ(proxy->at("enabled_if"), json({{"param", "method"}, {"values", {"ULR"}}}));
}

TEST_F(Inspect, GarbagePluginShowsLoadErrorWithReason) {
  write("junk/garbage.so", "this is not an ELF file\n");
  const std::string args = "--plugin-dir " + quote(dir() / "junk") + " nodes";
  const Result r = cli(args + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = r.out_json();
  const json* bad = find_by(j["plugins"], "name", "garbage");
  ASSERT_NE(bad, nullptr) << j["plugins"].dump(2);
  EXPECT_EQ(bad->at("state"), "load_error");
  EXPECT_THAT(bad->at("error").get<std::string>(), HasSubstr("not an ELF shared library"));
  EXPECT_NE(find_by(j["plugins"], "name", "testnodes"), nullptr);  // the others still load
  bool searched = false;
  for (const auto& d : j["searched"]) searched = searched || d.get<std::string>().find("junk") != std::string::npos;
  EXPECT_TRUE(searched);

  const Result text = cli(args);
  EXPECT_EQ(text.code, 0);
  EXPECT_THAT(text.out, HasSubstr("plugin garbage: load error: not an ELF shared library"));
  EXPECT_THAT(text.out, HasSubstr("plugin testnodes: loaded"));
}

TEST_F(Inspect, DescribeShowsTypeInFull) {
  const Result r = cli("describe test.add");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"test.add (v2)", "a + b + bias.", "plugin: testnodes", "first term", "optional", "bias",
                        "range [-1e+06, 1e+06]", "added to the sum"})
    EXPECT_THAT(r.out, HasSubstr(s));
  const Result j = cli("describe test.wait --json");
  ASSERT_EQ(j.code, 0) << j.err;
  const json t = j.out_json();
  EXPECT_EQ(t.at("id"), "test.wait");
  EXPECT_EQ(t.at("params").at(0).at("unit"), "s");
}

TEST_F(Inspect, DescribeUnknownTypeExits1NamingItAndSources) {
  const Result r = cli("describe nope");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("unknown node type 'nope'"));
  EXPECT_THAT(r.err, HasSubstr("testnodes"));
  EXPECT_THAT(r.err, HasSubstr("searched folders:"));
  EXPECT_TRUE(r.out.empty());
}

// A graph of test.* types needs only testnodes: once the index knows what
// each plugin registers, the shipped plugins (libtorch's among them) stay closed.
TEST_F(Inspect, AGraphOpensOnlyThePluginsOfItsTypesOnceIndexed) {
  write("g.json", kFiveNodes);
  const std::string env = "IBRFLOW_PLUGIN_INDEX=" + quote(dir() / "index.json");
  const Result first = cli("validate g.json -v", env);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_THAT(first.err, Not(HasSubstr("not opened"))) << "no index yet: every plugin is opened";
  EXPECT_TRUE(fs::exists(dir() / "index.json"));
  const Result second = cli("validate g.json -v", env);
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_THAT(second.err, HasSubstr("plugin testnodes"));
  EXPECT_THAT(second.err, ContainsRegex("plugin objects \\([^)]*\\): not opened"));
  EXPECT_THAT(second.err, Not(ContainsRegex("plugin testnodes \\([^)]*\\): not opened")));
  // Listing opens everything, index or not.
  const Result nodes = cli("nodes --json", env);
  ASSERT_EQ(nodes.code, 0) << nodes.err;
  for (const auto& p : nodes.out_json().at("plugins")) EXPECT_EQ(p.at("state"), "loaded") << p.dump();
}

TEST_F(Inspect, ValidateGoodGraphExits0) {
  write("g.json", kFiveNodes);
  const Result r = cli("validate g.json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("valid (5 nodes, 4 links)"));
  const Result j = cli("validate g.json --json --set c.value=7");
  EXPECT_EQ(j.code, 0) << j.err;
  EXPECT_EQ(j.out_json().at("ok"), true);
}

TEST_F(Inspect, ValidateUnknownParamExits2NamingNode) {
  write("g.json", R"({"ibrflow_graph": 1, "nodes": {
    "k": {"type": "test.const", "params": {"valeu": 1}}}})");
  const Result r = cli("validate g.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("g.json: error: node 'k': unknown param 'valeu'"));
  const Result j = cli("validate g.json --json");
  EXPECT_EQ(j.code, 2);
  const json d = j.out_json().at("diagnostics").at(0);
  EXPECT_EQ(d.at("node"), "k");
  EXPECT_EQ(d.at("level"), "error");
}

TEST_F(Inspect, ValidateBadLinkExits2NamingNode) {
  write("port.json", R"({"ibrflow_graph": 1, "nodes": {
    "a": {"type": "test.const"}, "s": {"type": "test.add"}},
    "links": ["a.out -> s.a", "a.out -> s.zz"]})");
  const Result port = cli("validate port.json");
  EXPECT_EQ(port.code, 2);
  EXPECT_THAT(port.err, HasSubstr("node 's'"));
  EXPECT_THAT(port.err, HasSubstr("unknown input port 'zz'"));

  write("node.json", R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"}},
    "links": ["a.out -> ghost.in"]})");
  const Result node = cli("validate node.json");
  EXPECT_EQ(node.code, 2);
  EXPECT_THAT(node.err, HasSubstr("unknown node 'ghost'"));
}

TEST_F(Inspect, ValidateMalformedJsonGivesLineAndColumn) {
  write("bad.json", "{\"ibrflow_graph\": 1,\n  \"nodes\": {,}}\n");
  const Result r = cli("validate bad.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.json: malformed JSON at line 2, column"));
}

TEST_F(Inspect, ValidateUnreadableFileOrBadSetExits1) {
  const Result missing = cli("validate missing.json");
  EXPECT_EQ(missing.code, 1);
  EXPECT_THAT(missing.err, HasSubstr("cannot read graph file 'missing.json'"));
  write("g.json", kFiveNodes);
  const Result set = cli("validate g.json --set c.nope=1");
  EXPECT_EQ(set.code, 1);
  EXPECT_THAT(set.err, HasSubstr("node 'c' (test.const) has no param 'nope'"));
  const Result value = cli("validate g.json --set c.value=abc");
  EXPECT_EQ(value.code, 1);
  EXPECT_THAT(value.err, HasSubstr("param 'value' must be a number"));
}

}  // namespace
}  // namespace ibrflow::clitest
