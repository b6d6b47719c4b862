#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/provenance.h"
#include "ibrflow/validate.h"
#include "test_util.h"
#include "testnodes.h"

#include <gtest/gtest.h>

#include <mutex>
#include <set>
#include <thread>

using namespace ibrflow;

namespace {

// a=1, b=2 -> s1 = a+b; s1 -> s2 (+10); c=5 independent -> s3 = c + bias
const char* kGraph = R"({"ibrflow_graph": 1, "id": "g",
  "nodes": {"a": {"type": "test.const", "params": {"value": 1}},
            "b": {"type": "test.const", "params": {"value": 2}},
            "s1": {"type": "test.add", "version": 2},
            "s2": {"type": "test.add", "version": 2, "params": {"bias": 10}},
            "c": {"type": "test.const", "params": {"value": 5}},
            "s3": {"type": "test.add", "version": 2, "params": {"bias": 1}}},
  "links": ["a.out -> s1.a", "b.out -> s1.b", "s1.out -> s2.a", "c.out -> s3.a"]})";

struct Fixture : ::testing::Test {
  test::TempDir tmp;
  Registry reg = test::test_registry();
  Cache cache{tmp / "cache"};
  Executor ex{reg, cache};

  RunResult run(const Graph& g, RunOptions o = {}) { return ex.run(g, o); }
  static std::set<std::string> computed(const RunResult& r) {
    std::set<std::string> s;
    for (const auto& n : r.nodes)
      if (!n.cache_hit) s.insert(n.node);
    return s;
  }
  static double value(const RunResult& r, const std::string& node) {
    return testnodes::read_value(r.find(node)->outputs.at("out"));
  }
};

using Executor_ = Fixture;

}  // namespace

TEST_F(Executor_, ComputesThenHitsTheCache) {
  Graph g = test::graph_from(kGraph);
  auto r1 = run(g);
  ASSERT_TRUE(r1.ok());
  EXPECT_EQ(computed(r1).size(), 6u);
  EXPECT_EQ(value(r1, "s2"), 13);
  EXPECT_EQ(value(r1, "s3"), 6);
  const int before = testnodes::run_count();
  auto r2 = run(g);
  ASSERT_TRUE(r2.ok());
  EXPECT_TRUE(computed(r2).empty());
  EXPECT_EQ(testnodes::run_count(), before);
  // Demand-driven: cached sinks need nothing upstream, not even a lookup.
  EXPECT_EQ(r2.nodes.size(), 2u);
  EXPECT_EQ(value(r2, "s2"), 13);
}

TEST_F(Executor_, ChangingOneParamRecomputesOnlyItsDownstream) {
  Graph g = test::graph_from(kGraph);
  run(g);
  apply_override(g, reg, "b.value=3");
  auto r = run(g);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(computed(r), (std::set<std::string>{"b", "s1", "s2"}));
  EXPECT_EQ(value(r, "s2"), 14);
}

TEST_F(Executor_, ParamsThatDoNotInvalidateKeepTheKey) {
  Graph g = test::graph_from(kGraph);
  const auto k1 = ex.keys(g);
  apply_override(g, reg, "a.verbosity=3");
  EXPECT_EQ(ex.keys(g), k1);
  apply_override(g, reg, "a.value=1.0");  // same value, other spelling
  EXPECT_EQ(ex.keys(g), k1);
  apply_override(g, reg, "a.value=1.5");
  EXPECT_NE(ex.keys(g).at("a"), k1.at("a"));
  EXPECT_NE(ex.keys(g).at("s2"), k1.at("s2"));
  EXPECT_EQ(ex.keys(g).at("s3"), k1.at("s3"));
}

TEST_F(Executor_, InputFilesAreKeyedByContentNotPath) {
  for (const char* d : {"p1", "p2"}) {
    std::filesystem::create_directories(tmp / d);
    write_file_atomic(tmp / d / "data.bin", "12345");
  }
  const char* t = R"({"ibrflow_graph": 1, "nodes": {"f": {"type": "test.file", "params": {"path": "data.bin"}}}})";
  const auto k1 = ex.keys(test::graph_from(t, tmp / "p1"));
  EXPECT_EQ(ex.keys(test::graph_from(t, tmp / "p2")), k1) << "moving the project changed the key";
  write_file_atomic(tmp / "p2" / "data.bin", "123456");
  EXPECT_NE(ex.keys(test::graph_from(t, tmp / "p2")), k1);
  auto r = run(test::graph_from(t, tmp / "p2"));
  EXPECT_EQ(value(r, "f"), 6);
  const char* missing =
      R"({"ibrflow_graph": 1, "nodes": {"f": {"type": "test.file", "params": {"path": "nope.bin"}}}})";
  try {
    run(test::graph_from(missing, tmp / "p1"));
    FAIL();
  } catch (const GraphInvalid& e) {
    EXPECT_NE(std::string(e.what()).find("node 'f': param 'path'"), std::string::npos) << e.what();
  }
}

TEST_F(Executor_, PathListParamsAndReferencedFilesAreHashed) {
  // What the file names, as a mesh param's references() would list it.
  auto refs = [](const std::filesystem::path& f) {
    return std::vector<std::filesystem::path>{f.parent_path() / (f.stem().string() + ".png")};
  };
  reg.add(NodeTypeBuilder("test.assets", 1)
              .output("out", DataType::Value, "")
              .param_path("mesh", "", "")
              .references(refs)
              .param_path_list("extra", "", "")
              .references(refs)
              .run([](NodeContext& ctx) {
                ctx.output("out").write_json("value.json", json{{"value", 0}});
              })
              .build());
  for (const char* d : {"scene", "car"}) std::filesystem::create_directories(tmp / d);
  write_file_atomic(tmp / "scene" / "m.obj", "v 0 0 0");
  write_file_atomic(tmp / "scene" / "m.png", "texture");
  write_file_atomic(tmp / "car" / "c.obj", "v 1 1 1");
  const char* t = R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.assets",
      "params": {"mesh": "scene/m.obj", "extra": "car/c.obj; "}}}})";
  const auto k0 = ex.keys(test::graph_from(t, tmp.path())).at("a");
  write_file_atomic(tmp / "scene" / "unrelated.txt", "not named by m.obj");
  EXPECT_EQ(ex.keys(test::graph_from(t, tmp.path())).at("a"), k0);
  write_file_atomic(tmp / "scene" / "m.png", "texture2");  // a named file changed
  const auto k1 = ex.keys(test::graph_from(t, tmp.path())).at("a");
  EXPECT_NE(k0, k1);
  write_file_atomic(tmp / "car" / "c.png", "paint");  // a listed file's named file appeared
  EXPECT_NE(ex.keys(test::graph_from(t, tmp.path())).at("a"), k1);
  const char* missing = R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.assets",
      "params": {"extra": "car/c.obj;car/none.obj"}}}})";
  EXPECT_THROW(ex.keys(test::graph_from(missing, tmp.path())), GraphInvalid);
  EXPECT_EQ(split_path_list(" a.obj ;; b.obj;"), (std::vector<std::string>{"a.obj", "b.obj"}));
}

TEST_F(Executor_, TargetsAndForce) {
  Graph g = test::graph_from(kGraph);
  RunOptions o;
  o.targets = {"s1"};
  auto r = run(g, o);
  EXPECT_EQ(computed(r), (std::set<std::string>{"a", "b", "s1"}));
  o.targets = {"s2"};
  o.force = {"s1"};
  r = run(g, o);
  EXPECT_EQ(computed(r), (std::set<std::string>{"s1", "s2"}));
  o.targets = {"ghost"};
  EXPECT_THROW(run(g, o), GraphInvalid);
  // Forcing an ancestor of a cached target recomputes it and its downstream.
  run(g);
  RunOptions f;
  f.force = {"b"};
  r = run(g, f);
  EXPECT_EQ(computed(r), (std::set<std::string>{"b", "s1", "s2"}));
}

TEST_F(Executor_, AForcedRecomputeReplacesTheCachedEntry) {
  Graph g = test::graph_from(kGraph);
  ASSERT_TRUE(run(g).ok());
  const auto meta = [&] {
    const auto hit = cache.lookup("test.add", ex.keys(g).at("s1"));
    return hit ? hit->at("out").meta().at("producer").dump() : std::string("not cached");
  };
  const std::string before = meta();
  RunOptions f;
  f.force = {"s1"};
  const auto r = run(g, f);
  ASSERT_TRUE(r.ok());
  const std::string after = meta();
  EXPECT_NE(after, before) << "the forced result was dropped for the old entry";
  EXPECT_EQ(Artifact::open(r.find("s1")->outputs.at("out")).meta().at("producer").dump(), after);
}

TEST_F(Executor_, NodesOutsideTheTargetsAreNotKeyedOrRun) {
  // "f" names a missing file, but --to s3 does not need it.
  Graph g = test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"c": {"type": "test.const"}, "s3": {"type": "test.add", "version": 2},
              "f": {"type": "test.file", "params": {"path": "missing.bin"}}},
    "links": ["c.out -> s3.a"]})",
                             tmp.path());
  RunOptions o;
  o.targets = {"s3"};
  auto r = run(g, o);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(computed(r), (std::set<std::string>{"c", "s3"}));
  EXPECT_THROW(run(g), GraphInvalid);
}

TEST_F(Executor_, AThrowingNodeFailsTheRunButIndependentBranchesFinish) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1, "id": "gr",
    "nodes": {"a": {"type": "test.const", "params": {"value": 1}},
              "bad": {"type": "test.fail", "params": {"message": "kaput"}},
              "after": {"type": "test.add", "version": 2},
              "ok": {"type": "test.add", "version": 2}},
    "links": ["a.out -> bad.in", "bad.out -> after.a", "a.out -> ok.a"]})");
  auto r = run(g);
  EXPECT_FALSE(r.ok());
  const auto* bad = r.find("bad");
  EXPECT_EQ(bad->state, NodeState::Failed);
  EXPECT_NE(bad->error.find("graph 'gr', node 'bad' (test.fail): kaput"), std::string::npos) << bad->error;
  EXPECT_EQ(r.find("after")->state, NodeState::Skipped);
  EXPECT_EQ(r.find("ok")->state, NodeState::Done);
  EXPECT_FALSE(std::filesystem::exists(cache.entry_dir("test.fail", bad->key)));
  auto r2 = run(g);
  EXPECT_TRUE(r2.find("ok")->cache_hit);
  EXPECT_EQ(r2.find("bad")->state, NodeState::Failed);
  const json report = r2.to_json(g);
  EXPECT_EQ(report.at("ok"), false);
  EXPECT_EQ(report.at("nodes").size(), r2.nodes.size());
}

TEST_F(Executor_, CancellationStopsRunningNodesAndCommitsNothing) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"w": {"type": "test.wait", "params": {"seconds": 30}},
              "next": {"type": "test.add", "version": 2}},
    "links": ["w.out -> next.a"]})");
  CancelToken token;
  RunOptions o;
  o.cancel = &token;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    token.cancel();
  });
  auto r = ex.run(g, o);
  stopper.join();
  EXPECT_TRUE(r.cancelled);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.find("w")->state, NodeState::Cancelled);
  EXPECT_EQ(r.find("next")->state, NodeState::Cancelled);
  EXPECT_FALSE(std::filesystem::exists(cache.entry_dir("test.wait", r.find("w")->key)));
  EXPECT_TRUE(std::filesystem::is_empty(tmp / "cache" / ".staging"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "cache" / "lease.json"));
}

TEST_F(Executor_, IndependentBranchesRunConcurrently) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"w1": {"type": "test.wait", "params": {"seconds": 0.3}},
              "w2": {"type": "test.wait", "params": {"seconds": 0.31}}}})");
  std::mutex m;
  int running = 0, most = 0;
  RunOptions o;
  o.jobs = 2;
  ex.run(g, o, [&](const RunEvent& e) {
    std::lock_guard lk(m);
    if (e.kind == RunEvent::Kind::Started) most = std::max(most, ++running);
    if (e.kind == RunEvent::Kind::Finished) --running;
  });
  EXPECT_EQ(most, 2);
}

TEST_F(Executor_, AnExclusiveNodeRunsAloneAndTheOthersStillInParallel) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"w1": {"type": "test.wait", "params": {"seconds": 0.1}},
              "w2": {"type": "test.wait", "params": {"seconds": 0.1}},
              "x": {"type": "test.wait_alone", "params": {"seconds": 0.1}},
              "w3": {"type": "test.wait", "params": {"seconds": 0.1}},
              "w4": {"type": "test.wait", "params": {"seconds": 0.1}}},
    "links": ["w1.out -> x.in"]})");
  std::mutex m;
  std::set<std::string> running;
  std::size_t most = 0, beside_x = 0;
  RunOptions o;
  o.jobs = 4;
  const auto r = ex.run(g, o, [&](const RunEvent& e) {
    std::lock_guard lk(m);
    if (e.kind == RunEvent::Kind::Started) running.insert(e.stats->node);
    if (e.kind != RunEvent::Kind::Started && e.kind != RunEvent::Kind::Finished) return;
    most = std::max(most, running.size());
    if (running.count("x")) beside_x = std::max(beside_x, running.size() - 1);
    if (e.kind == RunEvent::Kind::Finished) running.erase(e.stats->node);
  });
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(beside_x, 0u) << "a node ran beside the exclusive one";
  EXPECT_GE(most, 2u) << "the non-exclusive nodes no longer run in parallel";
}

TEST_F(Executor_, MultiInputsArriveInLinkOrder) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"x": {"type": "test.const", "params": {"value": 3}},
              "y": {"type": "test.const", "params": {"value": 1}},
              "z": {"type": "test.const", "params": {"value": 2}},
              "s": {"type": "test.sum"}},
    "links": ["x.out -> s.in", "y.out -> s.in", "z.out -> s.in"]})");
  auto r = run(g);
  const json v = json::parse(read_file(r.find("s")->outputs.at("out") / "value.json"));
  EXPECT_EQ(v.at("order"), json::parse("[3.0, 1.0, 2.0]"));
  std::swap(g.links[0], g.links[2]);
  EXPECT_NE(ex.keys(g).at("s"), Executor(reg, cache)
                                    .keys(test::graph_from(R"({"ibrflow_graph": 1,
    "nodes": {"x": {"type": "test.const", "params": {"value": 3}},
              "y": {"type": "test.const", "params": {"value": 1}},
              "z": {"type": "test.const", "params": {"value": 2}},
              "s": {"type": "test.sum"}},
    "links": ["x.out -> s.in", "y.out -> s.in", "z.out -> s.in"]})"))
                                    .at("s"));
}

TEST_F(Executor_, CorruptEntryIsRecomputedNotUsed) {
  Graph g = test::graph_from(kGraph);
  auto r1 = run(g);
  const auto dir = r1.find("s3")->outputs.at("out");
  write_file_atomic(dir / "value.json", "{\"value\": 999}");
  auto r2 = run(g);
  EXPECT_FALSE(r2.find("s3")->cache_hit);
  EXPECT_EQ(value(r2, "s3"), 6);
}

TEST_F(Executor_, PlaceholderNodesRefuseToRun) {
  Graph g = test::graph_from(R"({"ibrflow_graph": 1, "nodes": {"x": {"type": "vendor.gone"}}})");
  try {
    run(g);
    FAIL();
  } catch (const GraphInvalid& e) {
    EXPECT_NE(std::string(e.what()).find("'vendor.gone'"), std::string::npos);
  }
}

TEST_F(Executor_, ReportHasStatsPerNode) {
  Graph g = test::graph_from(kGraph);
  auto r = run(g);
  const json j = r.to_json(g);
  ASSERT_EQ(j.at("nodes").size(), 6u);
  for (const auto& n : j.at("nodes")) {
    for (const char* k : {"node", "type", "key", "state", "cache_hit", "wall_s", "cpu_s", "peak_rss_mb"})
      EXPECT_TRUE(n.contains(k)) << k;
    EXPECT_GT(n.at("peak_rss_mb").get<double>(), 0);
  }
}

TEST_F(Executor_, EveryOutputRecordsItsProducerAndCost) {
  Graph g = test::graph_from(kGraph);
  auto r = run(g);
  ASSERT_TRUE(r.ok());
  const Artifact a = Artifact::open(r.find("s2")->outputs.at("out"));
  const json& p = a.meta().at("producer");
  EXPECT_EQ(p.at("node"), "s2");
  EXPECT_EQ(p.at("type"), "test.add");
  EXPECT_EQ(p.at("version"), 2);
  EXPECT_GE(p.at("wall_s").get<double>(), 0.0);
  EXPECT_GE(p.at("cpu_s").get<double>(), 0.0);
  EXPECT_GT(p.at("peak_rss_mb").get<double>(), 0.0);
  EXPECT_FALSE(a.verify().has_value());
}

namespace {

const char* kTimedGraph = R"({"ibrflow_graph": 1, "id": "g",
  "nodes": {"a": {"type": "test.const", "params": {"value": 3}},
            "t": {"type": "test.timed"},
            "s": {"type": "test.add", "version": 2, "params": {"bias": 1}}},
  "links": ["a.out -> t.a", "t.out -> s.a"]})";

}  // namespace

TEST_F(Executor_, ProducerRecordsNameTheMachineTheRunAndWhatTheNodeRecorded) {
  Graph g = test::graph_from(kTimedGraph);
  RunOptions o;
  o.run_id = "run-one";
  auto r = run(g, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.run_id, "run-one");
  const json t = Artifact::open(r.find("t")->outputs.at("out")).meta().at("producer");
  const json a = Artifact::open(r.find("a")->outputs.at("out")).meta().at("producer");
  EXPECT_EQ(t.at("run_id"), "run-one");
  EXPECT_EQ(t.at("timed"), true);
  EXPECT_EQ(t.at("gl_renderer"), "test GL");
  EXPECT_EQ(a.at("timed"), false);
  EXPECT_TRUE(a.at("gl_renderer").is_null());
  for (const json* p : {&t, &a}) {
    EXPECT_EQ(p->at("host"), this_machine().host);
    EXPECT_FALSE(p->at("cpu_model").get<std::string>().empty());
    EXPECT_EQ(p->at("run_started").get<std::string>().size(), 20u) << *p;  // 2026-12-20T13:45:00Z
  }
  EXPECT_EQ(r.to_json(g).at("run_id"), "run-one");
  // Timing provenance flows downstream: s knows where t measured.
  const json sp = Artifact::open(r.find("s")->outputs.at("out")).meta().at("producer");
  const auto ts = timing_sources(sp);
  ASSERT_EQ(ts.size(), 1u);
  EXPECT_EQ(ts[0], (TimingSource{"t", "run-one", this_machine().host, "test GL"}));
  EXPECT_EQ(timing_sources(t).size(), 1u);
  EXPECT_TRUE(timing_sources(a).empty());
  // Without a given id every run gets its own.
  EXPECT_NE(run(g).run_id, run(g).run_id);
  // A node cannot pretend to have run elsewhere.
  g.find_node("t")->params["record_host"] = true;
  auto bad = run(g);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.find("t")->error.find("cannot record 'host'"), std::string::npos) << bad.find("t")->error;
}

TEST_F(Executor_, RetimeRunsTimedNodesOfOtherRunsAgainWithWhatTheyFeed) {
  Graph g = test::graph_from(kTimedGraph);
  RunOptions o;
  o.run_id = "first";
  ASSERT_EQ(computed(run(g, o)).size(), 3u);
  o.run_id = "second";
  EXPECT_TRUE(computed(run(g, o)).empty()) << "without --retime a cached time is reused";
  o.retime = true;
  auto r = run(g, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(computed(r), (std::set<std::string>{"t", "s"}));
  EXPECT_EQ(Artifact::open(r.find("t")->outputs.at("out")).meta().at("producer").at("run_id"), "second");
  EXPECT_EQ(value(r, "s"), 4);
  // Already timed in this run (a sweep's configurations share one id): nothing again.
  EXPECT_TRUE(computed(run(g, o)).empty());
}

TEST(Provenance, TimingOfOneRunIsNotMixedAndOtherRunsAreNamed) {
  const auto src = [](const char* node, const char* run, const char* gl) { return TimingSource{node, run, "h", gl}; };
  EXPECT_TRUE(timing_sources(json{{"timed", false}}).empty());
  EXPECT_TRUE(timing_sources(json(nullptr)).empty());
  const json rec = {{"timing_sources", json::array({src("a", "r1", "gl").to_json(), src("b", "r1", "").to_json()})}};
  const auto back = timing_sources(rec);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0], src("a", "r1", "gl"));
  EXPECT_EQ(back[1], src("b", "r1", ""));  // no GL: null in the record
  EXPECT_TRUE(rec["timing_sources"][1]["gl_renderer"].is_null());

  const TimingCheck one = check_timing({src("a", "r1", "gl"), src("b", "r1", "gl"), src("a", "r1", "gl")});
  EXPECT_FALSE(one.mixed);
  EXPECT_EQ(one.sources.size(), 2u) << "deduplicated";
  EXPECT_EQ(one.to_json().at("run_id"), "r1");
  const TimingCheck two = check_timing({src("a", "r1", "gl"), src("b", "r2", "gl"), src("c", "r2", "gl")});
  EXPECT_TRUE(two.mixed);
  EXPECT_NE(two.message.find("2 different runs"), std::string::npos) << two.message;
  EXPECT_NE(two.message.find("run r1 on host h (gl): 'a'"), std::string::npos) << two.message;
  EXPECT_NE(two.message.find("run r2 on host h (gl): 'b', 'c'"), std::string::npos) << two.message;
  EXPECT_FALSE(two.to_json().contains("run_id"));
  EXPECT_TRUE(check_timing({src("a", "r1", "gl"), src("b", "r1", "other GL")}).mixed) << "another GPU";
  EXPECT_TRUE(check_timing({src("a", "", "gl")}).mixed) << "no run id: an old entry";
  EXPECT_FALSE(check_timing({}).mixed) << "no timed producer at all: nothing to compare";
  EXPECT_NE(new_run_id(), new_run_id());
}
