#include "ibrflow/node.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>

using namespace ibrflow;

namespace {
ParamSpec spec_of(NodeTypeBuilder b) { return b.build().params.back(); }
bool mentions(const std::optional<std::string>& e, const std::string& s) {
  return e && e->find(s) != std::string::npos;
}
}  // namespace

TEST(Params, NumbersTypesAndRanges) {
  auto i = spec_of(NodeTypeBuilder("t", 1).param_int("count", 5, 1, 10, "", ""));
  EXPECT_FALSE(check_param(i, 5));
  EXPECT_TRUE(mentions(check_param(i, 11), "'count'"));
  EXPECT_TRUE(mentions(check_param(i, 11), "out of range"));
  EXPECT_TRUE(mentions(check_param(i, 2.5), "integer"));
  EXPECT_TRUE(mentions(check_param(i, "5"), "integer"));
  auto f = spec_of(NodeTypeBuilder("t", 1).param_float("sigma", 1.0, 0.0, std::nullopt, "px", ""));
  EXPECT_FALSE(check_param(f, 3));  // ints are numbers
  EXPECT_TRUE(mentions(check_param(f, -0.1), "out of range"));
  EXPECT_TRUE(mentions(check_param(f, true), "number"));
}

TEST(Params, EnumBoolStringVec) {
  auto e = spec_of(NodeTypeBuilder("t", 1).param_enum("mode", "slic", {"slic", "slico"}, ""));
  EXPECT_FALSE(check_param(e, "slico"));
  EXPECT_TRUE(mentions(check_param(e, "mslic"), "slic, slico"));
  auto b = spec_of(NodeTypeBuilder("t", 1).param_bool("on", true, ""));
  EXPECT_TRUE(mentions(check_param(b, 1), "true or false"));
  auto s = spec_of(NodeTypeBuilder("t", 1).param_path("file", "", ""));
  EXPECT_TRUE(mentions(check_param(s, 3), "string"));
  auto v = spec_of(NodeTypeBuilder("t", 1).param_vec("up", {0, 0, 1}, -1, 1, "", ""));
  EXPECT_FALSE(check_param(v, json::array({0, 1, 0})));
  EXPECT_TRUE(mentions(check_param(v, json::array({0, 1})), "3 numbers"));
  EXPECT_TRUE(mentions(check_param(v, json::array({0, 2, 0})), "out of range"));
}

TEST(Params, CanonicalFormIgnoresSpellingNotValue) {
  auto f = spec_of(NodeTypeBuilder("t", 1).param_float("x", 1.0, std::nullopt, std::nullopt, "", ""));
  EXPECT_EQ(canonical_param(f, 2), canonical_param(f, 2.0));
  EXPECT_EQ(canonical_param(f, 0.1), canonical_param(f, json::parse("0.10000000000000001")));
  EXPECT_NE(canonical_param(f, 0.1), canonical_param(f, 0.1000000001));
}

namespace {
enum class Mode { Fast, Exact };
struct Inner {
  double weight = 0.25;
};
struct Options {
  int count = 3;
  double sigma = 1.5;
  std::uint64_t seed = 7;
  bool fill = true;
  std::string name = "a";
  Mode mode = Mode::Exact;
  Inner inner;
};
const ParamTable<Options>& options_table() {
  static const auto t =
      ParamTable<Options>()
          .number("count", &Options::count, 1, 100, "items", "how many")
          .label("Count")
          .step(1)
          .number("sigma", &Options::sigma, 0.0, 10.0, "px", "blur")
          .group("filter")
          .number("seed", &Options::seed, 0, 4294967295.0, "", "seed")
          .advanced()
          .flag("fill", &Options::fill, "fill holes")
          .text("name", &Options::name, "a name")
          .choice("mode", &Options::mode, {{"fast", Mode::Fast}, {"exact", Mode::Exact}}, "speed or accuracy")
          .number(
              "weight", [](Options& o) -> double& { return o.inner.weight; }, 0.0, 1.0, "", "nested")
          .enabled_if("mode", {"exact"});
  return t;
}
}  // namespace

// Params named once: the table's defaults are the struct's, reading is
// generated, and a changed struct default changes the descriptor with it.
TEST(ParamTable, DefaultsComeFromTheStructAndReadingIsGenerated) {
  const NodeType t = NodeTypeBuilder("t.opts", 1).params(options_table()).run([](NodeContext&) {}).build();
  ASSERT_EQ(t.params.size(), 7u);
  EXPECT_EQ(t.default_params(), options_table().write(Options{}));
  EXPECT_EQ(t.find_param("count")->kind, ParamKind::Int);
  EXPECT_EQ(t.find_param("count")->label, "Count");
  EXPECT_EQ(t.find_param("count")->step, 1.0);
  EXPECT_EQ(t.find_param("sigma")->group, "filter");
  EXPECT_TRUE(t.find_param("seed")->advanced);
  EXPECT_EQ(t.find_param("mode")->default_value, "exact");
  EXPECT_EQ(t.find_param("mode")->choices, (std::vector<std::string>{"fast", "exact"}));
  for (const auto& p : t.params) EXPECT_FALSE(check_param(p, p.default_value)) << p.name;

  json j = t.default_params();
  j["count"] = 42, j["sigma"] = 0.5, j["seed"] = 4294967295ull, j["fill"] = false, j["name"] = "b", j["mode"] = "fast",
  j["weight"] = 0.75;
  const Options o = options_table().read(j);
  EXPECT_EQ(o.count, 42);
  EXPECT_EQ(o.sigma, 0.5);
  EXPECT_EQ(o.seed, 4294967295ull);
  EXPECT_FALSE(o.fill);
  EXPECT_EQ(o.name, "b");
  EXPECT_EQ(o.mode, Mode::Fast);
  EXPECT_EQ(o.inner.weight, 0.75);
  EXPECT_EQ(options_table().write(o), j);
  j["mode"] = "slow";
  EXPECT_THROW(options_table().read(j), std::invalid_argument);
}

// A family reusing another's table: the embedded params carry the prefix,
// the outer struct's defaults for its member, and read into that member.
struct Outer {
  int rounds = 2;
  Options opts = [] {
    Options o;
    o.count = 9;  // the embedding family's own default
    return o;
  }();
};
TEST(ParamTable, EmbeddedTablesArePrefixedAndReadIntoTheirMember) {
  const auto t = ParamTable<Outer>()
                     .number("rounds", &Outer::rounds, 1, 10, "", "rounds")
                     .embed(options_table(), &Outer::opts, "opts_", "Options");
  ASSERT_EQ(t.specs().size(), 1u + options_table().specs().size());
  const NodeType nt = NodeTypeBuilder("t.outer", 1).params(t).run([](NodeContext&) {}).build();
  EXPECT_EQ(nt.find_param("opts_count")->default_value, 9);
  EXPECT_EQ(nt.find_param("opts_sigma")->group, "Options");
  EXPECT_EQ(nt.find_param("opts_weight")->enabled_if_param, "opts_mode");
  EXPECT_EQ(nt.find_param("count"), nullptr);
  json j = nt.default_params();
  j["opts_count"] = 5, j["opts_weight"] = 0.5, j["rounds"] = 3;
  const Outer o = t.read(j);
  EXPECT_EQ(o.rounds, 3);
  EXPECT_EQ(o.opts.count, 5);
  EXPECT_EQ(o.opts.inner.weight, 0.5);
  EXPECT_EQ(o.opts.sigma, 1.5);
  EXPECT_EQ(t.write(o), j);
}

TEST(ParamTable, EnabledIfFollowsTheOtherParam) {
  const ParamSpec& w = options_table().specs().back();
  EXPECT_TRUE(param_enabled(w, options_table().write(Options{})));
  Options fast;
  fast.mode = Mode::Fast;
  EXPECT_FALSE(param_enabled(w, options_table().write(fast)));
  EXPECT_TRUE(param_enabled(options_table().specs().front(), json::object()));
  // A condition on a param the type does not have is a descriptor error.
  Registry r;
  ParamSpec bad = w;
  bad.enabled_if_param = "nope";
  EXPECT_THROW(r.add(NodeTypeBuilder("t.bad", 1).param(bad).run([](NodeContext&) {}).build()), std::runtime_error);
}

namespace {
struct Files {
  std::string mesh = "scene.obj";
  std::filesystem::path out_dir;
  std::string cars = "a.obj; b.obj";
  std::array<double, 3> at{1, 2.5, 0};
  std::array<double, 2> size{4, 3};
};
const ParamTable<Files>& files_table() {
  static const auto t = ParamTable<Files>()
                            .path("mesh", &Files::mesh, "mesh file")
                            .references([](const std::filesystem::path& f) { return std::vector{f}; })
                            .path("out_dir", &Files::out_dir, "where to write", false)
                            .path_list("cars", &Files::cars, "car meshes")
                            .vec("at", &Files::at, -10.0, 10.0, "m", "position")
                            .vec("size", &Files::size, 0.0, std::nullopt, "m", "extent");
  return t;
}
}  // namespace

// Paths and vectors declare the same specs as param_path / param_path_list /
// param_vec, and read back as the text written in the graph.
TEST(ParamTable, PathsAndVectorsMatchTheBuildersOwnKinds) {
  const NodeType by_hand = NodeTypeBuilder("t.hand", 1)
                               .param_path("mesh", "scene.obj", "mesh file")
                               .param_path("out_dir", "", "where to write", false)
                               .param_path_list("cars", "a.obj; b.obj", "car meshes")
                               .param_vec("at", {1, 2.5, 0}, -10.0, 10.0, "m", "position")
                               .param_vec("size", {4, 3}, 0.0, std::nullopt, "m", "extent")
                               .run([](NodeContext&) {})
                               .build();
  const NodeType t = NodeTypeBuilder("t.files", 1).params(files_table()).run([](NodeContext&) {}).build();
  ASSERT_EQ(t.params.size(), by_hand.params.size());
  for (std::size_t i = 0; i < t.params.size(); ++i) {
    const ParamSpec &a = t.params[i], &b = by_hand.params[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.kind, b.kind) << a.name;
    EXPECT_EQ(a.default_value, b.default_value) << a.name;
    EXPECT_EQ(a.min, b.min) << a.name;
    EXPECT_EQ(a.max, b.max) << a.name;
    EXPECT_EQ(a.path_is_input, b.path_is_input) << a.name;
    EXPECT_EQ(a.path_list, b.path_list) << a.name;
    EXPECT_FALSE(check_param(a, a.default_value)) << a.name;
  }
  EXPECT_TRUE(t.find_param("mesh")->references);
  EXPECT_FALSE(t.find_param("cars")->references);

  json j = t.default_params();
  j["mesh"] = "../m.ply", j["out_dir"] = "/tmp/o", j["cars"] = "c.obj", j["at"] = {-1, 0, 9}, j["size"] = {2, 0.5};
  const Files f = files_table().read(j);
  EXPECT_EQ(f.mesh, "../m.ply");
  EXPECT_EQ(f.out_dir, std::filesystem::path("/tmp/o"));
  EXPECT_EQ(f.cars, "c.obj");
  EXPECT_EQ(f.at, (std::array<double, 3>{-1, 0, 9}));
  EXPECT_EQ(f.size, (std::array<double, 2>{2, 0.5}));
  EXPECT_EQ(files_table().write(f), j);
}
