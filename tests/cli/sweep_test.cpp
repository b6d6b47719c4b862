// `ibrflow sweep`: one run per configuration against one cache, per-configuration
// exports, sweep.json / sweep.csv, failures and bad sweep specs.
#include "cli_harness.h"

#include <sstream>

namespace ibrflow::clitest {
namespace {

using ::testing::HasSubstr;

// kFiveNodes with a sweep of d's bias; e = a + b + d.bias + c + 0.5.
json five_with_bias_sweep() {
  json g = json::parse(kFiveNodes);
  g["sweeps"] = {{"db", {{"param", "d.bias"}, {"values", {0, 1}}}}};
  return g;
}

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_text(p));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream l(line);
    for (std::string c; std::getline(l, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

std::string state_of(const fs::path& report, const std::string& node) {
  const json r = json::parse(read_text(report));
  for (const auto& n : r.at("nodes"))
    if (n.at("node") == node) return n.at("state");
  return "absent";
}

class Sweep : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    write("g.json", five_with_bias_sweep().dump(2));
  }
  Result sweep(const std::string& args) const { return cli("sweep g.json --cache " + quote(cache()) + " " + args); }
};

TEST_F(Sweep, TwoByThreeRunsSixConfigurationsAgainstOneCache) {
  const Result r = sweep("--sweep cv=c.value=3,4,5 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = r.out_json();
  const fs::path out = dir() / "out/five-sweep";  // default folder
  EXPECT_EQ(json::parse(read_text(out / "sweep.json")), j);
  EXPECT_EQ(j.at("graph"), "five");
  EXPECT_EQ(j.at("sweeps").at("cv").at("param"), "c.value");
  EXPECT_EQ(j.at("sweeps").at("db").at("values"), json({0, 1}));
  const json& cs = j.at("configurations");
  ASSERT_EQ(cs.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const json& c = cs[i];
    EXPECT_EQ(c.at("index"), i);
    EXPECT_EQ(c.at("ok"), true);
    const double db = c.at("values").at("db"), cv = c.at("values").at("cv");
    EXPECT_EQ(db, i < 3 ? 0 : 1) << "the first sweep varies slowest";
    EXPECT_EQ(cv, 3 + double(i % 3));
    char name[8];
    std::snprintf(name, sizeof name, "%03zu", i);
    EXPECT_EQ(c.at("dir"), (out / name).string());
    // Exported exactly as `ibrflow run` exports, with the run report beside.
    const fs::path value = out / name / "e/out/value.json";
    ASSERT_TRUE(fs::exists(value)) << value;
    EXPECT_EQ(json::parse(read_text(value)).at("value"), 1 + 2 + db + cv + 0.5);
    EXPECT_EQ(c.at("metrics").at("e.out"), 1 + 2 + db + cv + 0.5);
    EXPECT_TRUE(fs::exists(out / name / "run_report.json"));
  }
  // The second configuration changes only c: d is a cache hit (so a and b are
  // not even looked at), c and e recompute.
  const fs::path second = out / "001/run_report.json";
  EXPECT_EQ(state_of(second, "d"), "cached");
  EXPECT_EQ(state_of(second, "c"), "done");
  EXPECT_EQ(state_of(second, "e"), "done");
  EXPECT_EQ(state_of(second, "a"), "absent");
  EXPECT_EQ(cs[1].at("nodes"), (json{{"cached", 1}, {"done", 2}}));
  // The fourth changes d's bias back at c = 3: a, b and c come from the cache.
  const fs::path fourth = out / "003/run_report.json";
  for (const char* n : {"a", "b", "c"}) EXPECT_EQ(state_of(fourth, n), "cached") << n;
  EXPECT_EQ(state_of(fourth, "d"), "done");
  EXPECT_THAT(r.err, HasSubstr("configuration 2/6 (001): db=0 cv=4"));
}

TEST_F(Sweep, CsvHasOneRowPerConfigurationWithSweptValuesAndNumbers) {
  ASSERT_EQ(sweep("--sweep cv=c.value=3,4,5 --out res").code, 0);
  const auto rows = read_csv(dir() / "res/sweep.csv");
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"index", "db", "cv", "ok", "wall_s", "e.out"}));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 6u) << i;
    EXPECT_EQ(rows[i][0], std::to_string(i - 1));
    EXPECT_EQ(rows[i][3], "true");
    EXPECT_GE(std::stod(rows[i][4]), 0.0);
    EXPECT_EQ(std::stod(rows[i][5]), 3 + std::stod(rows[i][1]) + std::stod(rows[i][2]) + 0.5);
  }
  EXPECT_EQ(rows[2][1], "0");
  EXPECT_EQ(rows[2][2], "4");
  EXPECT_EQ(rows[6][1], "1");
  EXPECT_EQ(rows[6][2], "5");
}

TEST_F(Sweep, MetricsArtifactsBecomeColumns) {
  write("m.json", R"({"ibrflow_graph": 1, "id": "blurs",
    "nodes": {"street": {"type": "ibr.image.pattern", "params": {"count": 2, "width": 48, "height": 32}},
              "blur": {"type": "ibr.image.blur"},
              "m": {"type": "ibr.eval.image_metrics"}},
    "links": ["street.images -> blur.images", "blur.images -> m.images", "street.images -> m.reference"],
    "sweeps": {"sigma": {"param": "blur.sigma", "values": [0.5, 3]}}})");
  const Result r = cli("sweep m.json --cache " + quote(cache()) + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json cs = r.out_json().at("configurations");
  ASSERT_EQ(cs.size(), 2u);
  const double sharp = cs[0].at("metrics").at("m.psnr_db"), soft = cs[1].at("metrics").at("m.psnr_db");
  EXPECT_GT(sharp, soft) << "a stronger blur costs PSNR";
  EXPECT_TRUE(cs[1].at("metrics").contains("m.ssim"));
  EXPECT_EQ(state_of(dir() / "out/blurs-sweep/001/run_report.json", "street"), "cached");
  const auto rows = read_csv(dir() / "out/blurs-sweep/sweep.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_THAT(rows[0], ::testing::Contains("m.psnr_db"));
  EXPECT_EQ(rows[0][1], "sigma");
  EXPECT_EQ(rows[1][1], "0.5");
}

TEST_F(Sweep, AFailingConfigurationExits3AfterTheOthersRan) {
  write("small.txt", "1234");
  write("f.json", R"({"ibrflow_graph": 1, "id": "files",
    "nodes": {"f": {"type": "test.file", "params": {"path": "small.txt"}}},
    "sweeps": {"file": {"param": "f.path", "values": ["small.txt", "missing.txt", "f.json"]}}})");
  const Result r = cli("sweep f.json --cache " + quote(cache()) + " --json");
  EXPECT_EQ(r.code, 3) << r.err;
  const json cs = r.out_json().at("configurations");
  ASSERT_EQ(cs.size(), 3u);
  EXPECT_EQ(cs[0].at("ok"), true);
  EXPECT_EQ(cs[0].at("metrics").at("f.out"), 4);
  EXPECT_EQ(cs[1].at("ok"), false);
  EXPECT_THAT(cs[1].at("error").get<std::string>(), HasSubstr("missing.txt"));
  EXPECT_EQ(cs[2].at("ok"), true) << "the configuration after the failure still ran";
  EXPECT_GT(cs[2].at("metrics").at("f.out").get<double>(), 4);
  EXPECT_THAT(r.err, HasSubstr("1 failed"));
  const auto rows = read_csv(dir() / "out/files-sweep/sweep.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[2][2], "false");
  EXPECT_EQ(rows[2][4], "") << "a failed configuration has no numbers";
}

TEST_F(Sweep, ANodeFailureFailsItsConfigurationAndKeepsIndependentBranches) {
  write("x.json", R"({"ibrflow_graph": 1, "id": "x",
    "nodes": {"k": {"type": "test.const"}, "bad": {"type": "test.fail"}},
    "sweeps": {"k": {"param": "k.value", "values": [1, 2]}}})");
  const Result r = cli("sweep x.json --cache " + quote(cache()) + " --json");
  EXPECT_EQ(r.code, 3) << r.err;
  const json cs = r.out_json().at("configurations");
  ASSERT_EQ(cs.size(), 2u);
  for (const auto& c : cs) {
    EXPECT_EQ(c.at("ok"), false);
    EXPECT_THAT(c.at("error").get<std::string>(), HasSubstr("node 'bad'"));
  }
  EXPECT_EQ(cs[1].at("metrics").at("k.out"), 2) << "the branch that worked is exported";
  EXPECT_TRUE(fs::exists(dir() / "out/x-sweep/001/k/out/value.json"));
}

TEST_F(Sweep, CommandLineReplacesAFileSweepsValues) {
  const Result r = sweep("--sweep db=7 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = r.out_json();
  ASSERT_EQ(j.at("configurations").size(), 1u);
  EXPECT_EQ(j.at("configurations")[0].at("metrics").at("e.out"), 1 + 2 + 7 + 3 + 0.5);
  EXPECT_EQ(j.at("sweeps").at("db"), (json{{"param", "d.bias"}, {"values", {7}}}));
  // A --set applies to every configuration.
  const Result s = sweep("--set c.value=10 --json");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(s.out_json().at("configurations")[1].at("metrics").at("e.out"), 1 + 2 + 1 + 10 + 0.5);
}

TEST_F(Sweep, BadSweepSpecsAreUsageErrorsNamingThem) {
  auto err_of = [&](const std::string& args) {
    const Result r = sweep(args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
    return r.err;
  };
  EXPECT_THAT(err_of("--sweep k=zz.value=1,2"), HasSubstr("--sweep 'k=zz.value=1,2': 'zz.value': unknown node 'zz'"));
  EXPECT_THAT(err_of("--sweep k=c.nope=1"), HasSubstr("node 'c' (test.const) has no param 'nope'"));
  EXPECT_THAT(err_of("--sweep k=c.verbosity=1,9"),
              HasSubstr("sweep 'k': value 9 for 'c.verbosity': param 'verbosity' = 9 is out of range"));
  EXPECT_THAT(err_of("--sweep k=c.value="), HasSubstr("sweep 'k': no values for 'c.value'"));
  EXPECT_THAT(err_of("--sweep ghost=1,2"), HasSubstr("graph 'five' has no sweep 'ghost' (sweeps: db)"));
  EXPECT_THAT(err_of("--sweep novalue"), HasSubstr("expected NAME=node.param=v1,v2"));
  EXPECT_THAT(err_of("--sweep other=d.bias=1,2"), HasSubstr("sweeps 'db' and 'other' both set 'd.bias'"));
  std::string many;
  for (int i = 0; i < 40; ++i) many += (i ? "," : "") + std::to_string(i);
  EXPECT_THAT(err_of("--sweep x=a.value=" + many + " --sweep y=b.value=" + many),
              HasSubstr("the sweeps give 3200 configurations (2 (db) x 40 (x) x 40 (y)); the limit is 1000"));

  write("plain.json", kFiveNodes);
  const Result none = cli("sweep plain.json --cache " + quote(cache()));
  EXPECT_EQ(none.code, 1);
  EXPECT_THAT(none.err, HasSubstr("nothing to sweep"));
  EXPECT_FALSE(fs::exists(dir() / "out")) << "nothing runs before the sweeps are checked";

  // A bad sweep in the file is a graph error, like any other.
  json g = five_with_bias_sweep();
  g["sweeps"]["db"]["values"] = {0, 2e6};
  write("bad.json", g.dump());
  const Result bad = cli("sweep bad.json --cache " + quote(cache()));
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("bad.json: error: sweep 'db': value 2000000.0 for 'd.bias'"));
  EXPECT_EQ(cli("validate bad.json").code, 2);
}

}  // namespace
}  // namespace ibrflow::clitest

namespace ibrflow::clitest {
namespace {

// a -> t (timed) -> s; the sweep varies t's scale, so the first
// configuration can find t cached by an earlier run while the second
// measures it anew.
const char* kTimedSweep = R"({"ibrflow_graph": 1, "id": "timed",
  "nodes": {"a": {"type": "test.const", "params": {"value": 3}},
            "t": {"type": "test.timed"},
            "s": {"type": "test.add", "version": 2, "params": {"bias": 1}}},
  "links": ["a.out -> t.a", "t.out -> s.a"],
  "sweeps": {"ts": {"param": "t.scale", "values": [1, 2, 4]}}})";

TEST_F(Sweep, FrameTimesOfAnotherRunAreRefusedUntilRetimedInTheSweep) {
  write("t.json", kTimedSweep);
  const std::string cache_arg = "--cache " + quote(cache());
  ASSERT_EQ(cli("run t.json " + cache_arg).code, 0);  // t at scale 1 belongs to that run
  const Result refused = cli("sweep t.json --json " + cache_arg);
  EXPECT_EQ(refused.code, 3) << refused.err;
  const json rj = refused.out_json();
  const auto& rc = rj.at("configurations");
  ASSERT_EQ(rc.size(), 3u);
  EXPECT_EQ(rc[0].at("ok"), true) << "one run so far: compares with itself";
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_EQ(rc[i].at("ok"), false) << i;
    EXPECT_THAT(rc[i].at("error").get<std::string>(), HasSubstr("different runs")) << i;
    EXPECT_THAT(rc[i].at("error").get<std::string>(), HasSubstr("--retime")) << i;
    EXPECT_EQ(rc[i].at("timing").at("mixed"), true);
  }
  const Result kept = cli("sweep t.json --json --allow-mixed-timing " + cache_arg);
  ASSERT_EQ(kept.code, 0) << kept.err;
  EXPECT_EQ(kept.out_json().at("configurations")[1].at("metrics").at("timing_mixed"), 1);

  const Result retimed = cli("sweep t.json --json --retime " + cache_arg);
  ASSERT_EQ(retimed.code, 0) << retimed.err;
  const json j = retimed.out_json();
  const std::string run = j.at("run_id");
  EXPECT_FALSE(j.at("host").get<std::string>().empty());
  const auto& cs = j.at("configurations");
  ASSERT_EQ(cs.size(), 3u);
  for (const auto& c : cs) {
    EXPECT_EQ(c.at("ok"), true);
    EXPECT_EQ(c.at("timing").at("mixed"), false);
    EXPECT_EQ(c.at("timing").at("run_id"), run);
    EXPECT_FALSE(c.at("metrics").contains("timing_mixed"));
    EXPECT_EQ(state_of(c.at("dir").get<std::string>() + "/run_report.json", "t"), "done");
  }
  // The same sweep again is all cache hits and still one run's figures.
  const Result again = cli("sweep t.json --json " + cache_arg);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out_json().at("configurations")[2].at("timing").at("run_id"), run);
  // The summary over configurations: s.out = 3 x scale + 1 over scales 1, 2, 4.
  const json& s = j.at("summary").at("s.out");
  EXPECT_DOUBLE_EQ(s.at("mean"), (4.0 + 7.0 + 13.0) / 3.0);
  EXPECT_NEAR(s.at("std").get<double>(), 4.582575694955840, 1e-12);
  EXPECT_EQ(s.at("n"), 3);
  EXPECT_EQ(s.at("min"), 4.0);
  EXPECT_EQ(s.at("max"), 13.0);
}

}  // namespace
}  // namespace ibrflow::clitest
