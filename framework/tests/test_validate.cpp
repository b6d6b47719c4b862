// Every validation error names the offending item.
#include "ibrflow/validate.h"
#include "test_util.h"

#include <gtest/gtest.h>

using namespace ibrflow;

namespace {

std::string errors_of(const std::string& text) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(text);
  auto v = validate_graph(g, reg);
  EXPECT_FALSE(v.ok()) << text;
  return v.summary();
}

const char* kGood = R"({"ibrflow_graph": 1, "id": "g",
  "nodes": {"a": {"type": "test.const", "version": 1, "params": {"value": 1.0}},
            "b": {"type": "test.const", "version": 1},
            "s": {"type": "test.add", "version": 2, "params": {"bias": 0.5}}},
  "links": ["a.out -> s.a", "b.out -> s.b"]})";

}  // namespace

TEST(Validate, GoodGraphIsOk) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(kGood);
  auto v = validate_graph(g, reg);
  EXPECT_TRUE(v.ok()) << v.summary();
}

TEST(Validate, MalformedJsonReportsLineAndColumn) {
  try {
    parse_graph("{\n  \"ibrflow_graph\": 1,\n  \"nodes\": {,}\n}", "bad.json");
    FAIL();
  } catch (const GraphParseError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find("line 3"), std::string::npos) << m;
    EXPECT_NE(m.find("column 13"), std::string::npos) << m;
  }
}

TEST(Validate, StructuralErrorsNameTheField) {
  auto msg = [](const std::string& t) {
    try {
      parse_graph(t, "g.json");
    } catch (const GraphParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg(R"({"nodes": {}})").find("ibrflow_graph"), std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 9, "nodes": {}})").find("newer"), std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 1, "nodes": {}, "extra": 1})").find("'extra'"), std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 1, "nodes": {"a.b": {"type": "x"}}})").find("'a.b'"), std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 1, "nodes": {"a": {}}})").find("node 'a': missing 'type'"), std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "x", "version": 0}}})").find("'version'"),
            std::string::npos);
  EXPECT_NE(msg(R"({"ibrflow_graph": 1, "nodes": {}, "links": ["a.out b.in"]})").find("a.out b.in"), std::string::npos);
  // Found by the fuzzer: a number too large for a double is bad JSON too.
  EXPECT_NE(msg("{\"ibrflow_graph\": 1e999999, \"nodes\": {}}").find("invalid JSON"), std::string::npos);
}

TEST(Validate, UnknownTypeListsPluginsAndFolders) {
  const auto s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"x": {"type": "ibr.nope"}}})");
  EXPECT_NE(s.find("node 'x'"), std::string::npos) << s;
  EXPECT_NE(s.find("'ibr.nope'"), std::string::npos) << s;
  EXPECT_NE(s.find("loaded plugins"), std::string::npos) << s;
  EXPECT_NE(s.find("searched folders"), std::string::npos) << s;
}

TEST(Validate, UnknownParamWrongTypeOutOfRange) {
  auto s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const", "params": {"valu": 1}}}})");
  EXPECT_NE(s.find("node 'a': unknown param 'valu'"), std::string::npos) << s;
  EXPECT_NE(s.find("known: value"), std::string::npos) << s;
  s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const", "params": {"value": "x"}}}})");
  EXPECT_NE(s.find("param 'value' must be a number"), std::string::npos) << s;
  s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const", "params": {"verbosity": 7}}}})");
  EXPECT_NE(s.find("'verbosity' = 7 is out of range"), std::string::npos) << s;
}

TEST(Validate, UnknownPortAndIncompatibleLink) {
  auto s =
      errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"}, "s": {"type": "test.add", "version": 2}},
                          "links": ["a.output -> s.a"]})");
  EXPECT_NE(s.find("unknown output port 'output'"), std::string::npos) << s;
  s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"}, "s": {"type": "test.add", "version": 2}},
                     "links": ["a.out -> s.c"]})");
  EXPECT_NE(s.find("unknown input port 'c'"), std::string::npos) << s;
  s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"}, "s": {"type": "test.add", "version": 2}},
                     "links": ["a.out -> s.a", "a.out -> s.a"]})");
  EXPECT_NE(s.find("input 'a' has more than one link"), std::string::npos) << s;
  s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"s": {"type": "test.add", "version": 2}},
                     "links": ["ghost.out -> s.a"]})");
  EXPECT_NE(s.find("unknown node 'ghost'"), std::string::npos) << s;
}

TEST(Validate, IncompatibleTypesAreRefused) {
  Registry reg = test::test_registry();
  reg.add(NodeTypeBuilder("test.img", 1).output("images", DataType::ImageSet, "").run([](NodeContext&) {}).build());
  Graph g = test::graph_from(
      R"({"ibrflow_graph": 1, "nodes": {"i": {"type": "test.img"}, "s": {"type": "test.add", "version": 2}},
                                 "links": ["i.images -> s.a"]})");
  const auto s = validate_graph(g, reg).summary();
  EXPECT_NE(s.find("incompatible types, output 'images' is images but input 'a' takes value"), std::string::npos) << s;
}

TEST(Validate, CycleNamesItsNodes) {
  const auto s = errors_of(R"({"ibrflow_graph": 1, "nodes": {
      "a": {"type": "test.add", "version": 2}, "b": {"type": "test.add", "version": 2},
      "c": {"type": "test.add", "version": 2}},
    "links": ["a.out -> b.a", "b.out -> c.a", "c.out -> a.a"]})");
  EXPECT_NE(s.find("cycle: a -> b -> c -> a"), std::string::npos) << s;
}

TEST(Validate, MissingRequiredInput) {
  const auto s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"s": {"type": "test.add", "version": 2}}})");
  EXPECT_NE(s.find("node 's': required input 'a' (value) is not linked"), std::string::npos) << s;
  EXPECT_EQ(s.find("'b'"), std::string::npos) << "optional input reported: " << s;
}

TEST(Validate, NewerVersionThanPluginIsAnError) {
  const auto s = errors_of(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const", "version": 3}}})");
  EXPECT_NE(s.find("node 'a': saved with version 3"), std::string::npos) << s;
  EXPECT_NE(s.find("version 1"), std::string::npos) << s;
}

TEST(Validate, OlderVersionGoesThroughUpgradeHook) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"},
      "s": {"type": "test.add", "version": 1, "params": {"offset": 2.5}}}, "links": ["a.out -> s.a"]})");
  auto v = validate_graph(g, reg);
  ASSERT_TRUE(v.ok()) << v.summary();
  EXPECT_EQ(g.find_node("s")->version, 2);
  EXPECT_EQ(g.find_node("s")->params.at("bias"), 2.5);
  EXPECT_FALSE(g.find_node("s")->params.contains("offset"));
}

TEST(Validate, GraphInputsFeedParamsAndAreChecked) {
  Registry reg = test::test_registry();
  const char* t = R"({"ibrflow_graph": 1, "inputs": {"v": {"kind": "float", "default": 4}},
      "nodes": {"a": {"type": "test.const", "params": {"value": {"input": "v"}}}}})";
  Graph g = test::graph_from(t);
  ASSERT_TRUE(validate_graph(g, reg).ok());
  EXPECT_EQ(resolve_params(g, g.nodes[0], *reg.find("test.const")).at("value"), 4);
  apply_override(g, reg, "v=7.5");
  EXPECT_EQ(resolve_params(g, g.nodes[0], *reg.find("test.const")).at("value"), 7.5);
  apply_override(g, reg, "a.verbosity=2");
  EXPECT_EQ(g.nodes[0].params.at("verbosity"), 2);
  EXPECT_THROW(apply_override(g, reg, "a.verbosity=9"), std::invalid_argument);
  EXPECT_THROW(apply_override(g, reg, "zz.value=1"), std::invalid_argument);
  EXPECT_THROW(apply_override(g, reg, "a.nope=1"), std::invalid_argument);
  EXPECT_THROW(apply_override(g, reg, "nope=1"), std::invalid_argument);
  Graph bad = test::graph_from(
      R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const", "params": {"value": {"input": "w"}}}}})");
  EXPECT_NE(validate_graph(bad, reg).summary().find("unknown graph input 'w'"), std::string::npos);
}

TEST(Validate, PlaceholderKeepsSavedDataAndRoundTripsExactly) {
  Registry reg = test::test_registry();
  const std::string text = R"({
  "ibrflow_graph": 1,
  "id": "g",
  "nodes": {
    "a": {
      "type": "test.const",
      "version": 1,
      "params": {
        "value": 0.25
      }
    },
    "x": {
      "type": "vendor.missing",
      "version": 7,
      "params": {
        "deep": {
          "list": [
            1,
            2.5,
            "three"
          ]
        }
      }
    }
  },
  "links": [
    "a.out -> x.in"
  ],
  "ui": {
    "a": {
      "pos": [
        10,
        20
      ]
    }
  }
}
)";
  Graph g = test::graph_from(text);
  auto v = validate_graph(g, reg);
  EXPECT_FALSE(v.ok());
  EXPECT_NE(v.summary().find("kept as a placeholder"), std::string::npos);
  EXPECT_EQ(serialize_graph(g), text);
  test::TempDir t;
  save_graph_file(g, t / "g.json");
  EXPECT_EQ(serialize_graph(load_graph_file(t / "g.json")), text);
}

TEST(Validate, ExportsRoundTripAndMustNameNodes) {
  const std::string text = R"({"ibrflow_graph": 1, "id": "g",
    "nodes": {"a": {"type": "test.const", "version": 1}, "s": {"type": "test.add", "version": 2}},
    "links": ["a.out -> s.a", "a.out -> s.b"], "exports": ["a"]})";
  Graph g = parse_graph(text, "e.json");
  ASSERT_EQ(g.exports, std::vector<std::string>{"a"});
  EXPECT_EQ(parse_graph(serialize_graph(g), "again").exports, g.exports);
  Registry reg = test::test_registry();
  EXPECT_TRUE(validate_graph(g, reg).ok());
  g.exports = {"nope"};
  const auto v = validate_graph(g, reg);
  EXPECT_FALSE(v.ok());
  EXPECT_NE(v.summary().find("exports: no node 'nope'"), std::string::npos) << v.summary();
  EXPECT_THROW(parse_graph(R"({"ibrflow_graph": 1, "exports": "a"})", "x"), GraphParseError);
  EXPECT_THROW(parse_graph(R"({"ibrflow_graph": 1, "exports": [3]})", "x"), GraphParseError);
}
