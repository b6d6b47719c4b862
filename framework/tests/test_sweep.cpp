// Graph "sweeps": parsing, byte-exact round trip, validation naming the
// sweep/node/param/value, the configuration product, and the number table.
#include "ibrflow/artifact.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/sweep.h"
#include "ibrflow/validate.h"
#include "test_util.h"

#include <gtest/gtest.h>

using namespace ibrflow;

namespace {

const char* kSwept = R"({"ibrflow_graph": 1, "id": "g",
  "inputs": {"v": {"kind": "float", "default": 1}},
  "nodes": {"a": {"type": "test.const", "params": {"value": {"input": "v"}}},
            "s": {"type": "test.add", "version": 2}},
  "links": ["a.out -> s.a"],
  "sweeps": {"bias": {"param": "s.bias", "values": [0, 0.5]}, "v": {"param": "v", "values": [1, 2, 3]}}})";

std::string sweep_errors(const std::string& sweeps) {
  json j = json::parse(kSwept);
  j["sweeps"] = json::parse(sweeps);
  Registry reg = test::test_registry();
  Graph g = test::graph_from(j.dump());
  const auto v = validate_graph(g, reg);
  EXPECT_FALSE(v.ok()) << sweeps;
  return v.summary();
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<GraphSweep> two_by_three() { return {{"x", "s.bias", {0, 1}}, {"y", "v", {10, 20, 30}}}; }

void write_artifact(const fs::path& dir, DataType t, const std::string& file, const std::string& text) {
  ArtifactWriter w(dir, t);
  w.write_text(file, text);
  w.finish();
}

}  // namespace

TEST(Sweeps, ParseAndRoundTripByteExactly) {
  Graph g = parse_graph(kSwept, "s.json");
  ASSERT_EQ(g.sweeps.size(), 2u);
  EXPECT_EQ(g.sweeps[0].name, "bias");
  EXPECT_EQ(g.sweeps[0].param, "s.bias");
  EXPECT_EQ(g.sweeps[0].values, (std::vector<json>{0, 0.5}));
  EXPECT_EQ(g.sweeps[1].name, "v") << "file order is kept";
  g.ui = json{{"a", {{"pos", {1, 2}}}}};
  g.exports = {"a"};
  const std::string text = serialize_graph(g);
  EXPECT_EQ(serialize_graph(parse_graph(text, "again")), text);
  // "sweeps" sits between "exports" and "ui", as graph_to_json orders fields.
  const auto e = text.find("\"exports\""), s = text.find("\"sweeps\""), u = text.find("\"ui\"");
  EXPECT_TRUE(e < s && s < u) << text;
  g.sweeps.clear();
  EXPECT_FALSE(has(serialize_graph(g), "sweeps")) << "no empty field is written";
}

TEST(Sweeps, MalformedSweepsAreParseErrorsNamingTheSweep) {
  auto msg = [](const std::string& sweeps) {
    try {
      parse_graph(R"({"ibrflow_graph": 1, "nodes": {}, "sweeps": )" + sweeps + "}", "x.json");
    } catch (const GraphParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_TRUE(has(msg("[1]"), "'sweeps' must be an object"));
  EXPECT_TRUE(has(msg(R"({"k": 3})"), "sweep 'k' must be an object"));
  EXPECT_TRUE(has(msg(R"({"k": {"values": [1]}})"), "sweep 'k': 'param' must be"));
  EXPECT_TRUE(has(msg(R"({"k": {"param": "a.value", "values": 1}})"), "sweep 'k': 'values' must be an array"));
  EXPECT_TRUE(has(msg(R"({"k": {"param": "a.value", "values": [], "step": 1}})"), "sweep 'k': unknown field 'step'"));
  EXPECT_TRUE(has(msg(R"({"a.b": {"param": "a.value", "values": []}})"), "sweep 'a.b': names may hold only"));
}

TEST(Sweeps, ValidGraphSweepsPass) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(kSwept);
  const auto v = validate_graph(g, reg);
  EXPECT_TRUE(v.ok()) << v.summary();
}

TEST(Sweeps, ValidationNamesTheUnknownNodeParamAndInput) {
  EXPECT_TRUE(
      has(sweep_errors(R"({"k": {"param": "zz.value", "values": [1]}})"), "sweep 'k': 'zz.value': unknown node 'zz'"));
  EXPECT_TRUE(has(sweep_errors(R"({"k": {"param": "s.nope", "values": [1]}})"),
                  "sweep 'k': 's.nope': node 's' (test.add) has no param 'nope'"));
  EXPECT_TRUE(has(sweep_errors(R"({"k": {"param": "w", "values": [1]}})"),
                  "sweep 'k': 'w': unknown graph input 'w' (inputs: v)"));
}

TEST(Sweeps, EachValueIsCheckedAgainstTheParamSpec) {
  const std::string e = sweep_errors(R"({"k": {"param": "a.verbosity", "values": [1, 9, "x"]}})");
  EXPECT_TRUE(has(e, "sweep 'k': value 9 for 'a.verbosity': param 'verbosity' = 9 is out of range")) << e;
  EXPECT_TRUE(has(e, "sweep 'k': value \"x\" for 'a.verbosity': param 'verbosity' must be an integer")) << e;
  EXPECT_FALSE(has(e, "value 1 ")) << "valid values are not reported: " << e;
  // A graph input's value is checked against the params it feeds.
  const std::string in = sweep_errors(R"({"k": {"param": "v", "values": [2, true]}})");
  EXPECT_TRUE(has(in, "sweep 'k': value true for 'v': graph input 'v' feeds node 'a': param 'value' must be a number"))
      << in;
  EXPECT_TRUE(has(sweep_errors(R"({"k": {"param": "s.bias", "values": [2e6]}})"), "out of range"));
}

TEST(Sweeps, EmptyDuplicateAndReservedSweepsAreErrors) {
  EXPECT_TRUE(has(sweep_errors(R"({"k": {"param": "s.bias", "values": []}})"), "sweep 'k': no values for 's.bias'"));
  EXPECT_TRUE(has(sweep_errors(R"({"k": {"param": "s.bias", "values": [1]}, "m": {"param": "s.bias", "values": [2]}})"),
                  "sweeps 'k' and 'm' both set 's.bias'"));
  EXPECT_TRUE(has(sweep_errors(R"({"ok": {"param": "s.bias", "values": [1]}})"), "sweep 'ok': the name is taken"));
}

TEST(Sweeps, ConfigurationsAreTheProductLastSweepFastest) {
  const auto c = sweep_configurations(two_by_three());
  ASSERT_EQ(c.size(), 6u);
  EXPECT_EQ(c[0].values, (json{{"x", 0}, {"y", 10}}));
  EXPECT_EQ(c[1].values, (json{{"x", 0}, {"y", 20}}));
  EXPECT_EQ(c[3].values, (json{{"x", 1}, {"y", 10}}));
  EXPECT_EQ(c[5].values, (json{{"x", 1}, {"y", 30}}));
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c[i].index, i);
  EXPECT_EQ(sweep_configurations({{"one", "s.bias", {7}}}).size(), 1u);
}

TEST(Sweeps, TooManyOrNoConfigurationsAreRefused) {
  try {
    sweep_configurations(two_by_three(), 5);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(has(e.what(), "the sweeps give 6 configurations (2 (x) x 3 (y)); the limit is 5")) << e.what();
  }
  // A product that would overflow is refused without multiplying it out.
  std::vector<json> many(100000, 1);
  std::vector<GraphSweep> huge(4, GraphSweep{"h", "s.bias", many});  // 1e20 > 2^64
  try {
    sweep_configurations(huge);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(has(e.what(), "more than 1000 configurations")) << e.what();
  }
  EXPECT_THROW(sweep_configurations({{"x", "s.bias", {}}}), std::invalid_argument);
  EXPECT_THROW(sweep_configurations({}), std::invalid_argument);
}

TEST(Sweeps, ApplyConfigurationSetsParamsAndInputs) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(kSwept);
  const auto sweeps = two_by_three();
  apply_configuration(g, reg, sweeps, sweep_configurations(sweeps)[5]);
  EXPECT_EQ(g.find_node("s")->params.at("bias"), 1);
  EXPECT_EQ(g.find_input("v")->default_value, 30);
  EXPECT_EQ(resolve_params(g, *g.find_node("a"), *reg.find("test.const")).at("value"), 30);
  SweepConfig bad{0, json{{"x", "text"}, {"y", 1}}};
  try {
    apply_configuration(g, reg, sweeps, bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(has(e.what(), "sweep 'x': value \"text\" for 's.bias': param 'bias' must be a number")) << e.what();
  }
}

TEST(Sweeps, ValuesFromTextFollowSetRules) {
  EXPECT_EQ(split_sweep_values("1,2.5,3"), (std::vector<std::string>{"1", "2.5", "3"}));
  EXPECT_EQ(split_sweep_values("[1,2],[3,4]"), (std::vector<std::string>{"[1,2]", "[3,4]"}));
  EXPECT_EQ(split_sweep_values(R"("a,b",c,{"k":[1,2]})"),
            (std::vector<std::string>{R"("a,b")", "c", R"({"k":[1,2]})"}));
  EXPECT_EQ(split_sweep_values(R"("q\",x",y)"), (std::vector<std::string>{R"("q\",x")", "y"}));
  EXPECT_EQ(split_sweep_values("a,,b"), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_TRUE(split_sweep_values("").empty());
  Registry reg = test::test_registry();
  Graph g =
      test::graph_from(R"({"ibrflow_graph": 1, "nodes": {"f": {"type": "test.fail"}, "a": {"type": "test.const"}}})");
  EXPECT_EQ(param_value_from_text(g, reg, "a.value", "2.5"), 2.5);
  EXPECT_EQ(param_value_from_text(g, reg, "f.message", "12"), "12") << "string params take the text";
  EXPECT_EQ(param_value_from_text(g, reg, "f.message", "\"hi\""), "hi");
  EXPECT_THROW(param_value_from_text(g, reg, "a.nope", "1"), std::invalid_argument);
}

TEST(Sweeps, CollectNumbersByDataType) {
  test::TempDir t;
  write_artifact(
      t / "m", DataType::Metrics, "metrics.json",
      R"({"values": {"psnr": 31.5, "n": 4, "flag": true, "name": "x"}, "tables": {"t": {"columns": ["a"], "rows": [[1]]}}})");
  write_artifact(t / "r", DataType::Report, "report.json",
                 R"({"methods": {"FPLAN": {"psnr": 20, "pareto": true, "timing": {"fps": 60}, "list": [1, 2]}},
                     "scene": "street", "peak_rss_mb": 12})");
  write_artifact(t / "v", DataType::Value, "value.json", R"({"value": 6.5})");
  write_artifact(t / "o", DataType::Value, "value.json", R"({"value": {"sum": 3, "order": [1, 2]}})");
  write_artifact(t / "i", DataType::ImageSet, "index.json", R"({"values": {"psnr": 1}})");
  const json n = collect_numbers({{"met", "metrics", t / "m"},
                                  {"rep", "report", t / "r"},
                                  {"e", "out", t / "v"},
                                  {"s", "out", t / "o"},
                                  {"img", "images", t / "i"}});
  EXPECT_EQ(n, (json{{"met.psnr", 31.5},
                     {"met.n", 4},
                     {"rep.methods.FPLAN.psnr", 20},
                     {"rep.methods.FPLAN.timing.fps", 60},
                     {"e.out", 6.5},
                     {"s.out.sum", 3}}))
      << n.dump();

  write_artifact(t / "bad", DataType::Metrics, "metrics.json", "{not json");
  try {
    collect_numbers({{"met", "metrics", t / "bad"}});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), (t / "bad" / "metrics.json").string())) << e.what();
  }
}

TEST(Sweeps, CsvHasSweptValuesThenEveryNumber) {
  const auto sweeps = std::vector<GraphSweep>{{"x", "s.bias", {0, 1}}, {"mode", "f.message", {"a,b", "c"}}};
  const auto c = sweep_configurations(sweeps);
  std::vector<SweepRow> rows;
  rows.push_back({c[0], true, 0.5, json{{"e.out", 1.5}}});
  rows.push_back({c[1], false, 0.25, json::object()});
  rows.push_back({c[2], true, 1, json{{"e.out", 2}, {"m.psnr", 30}}});
  EXPECT_EQ(sweep_csv(sweeps, rows),
            "index,x,mode,ok,wall_s,e.out,m.psnr\n"
            "0,0,\"a,b\",true,0.5,1.5,\n"
            "1,0,c,false,0.25,,\n"
            "2,1,\"a,b\",true,1.0,2,30\n");
}
