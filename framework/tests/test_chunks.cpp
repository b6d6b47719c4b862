// Chunked nodes and entry leases: a chunked run equals the whole run file
// for file; each chunk is an entry, so only a failed chunk is computed
// again; jobs (ibrflow run-chunk) run one chunk or the merge against the
// cache; an entry another process holds is waited for, never computed twice.
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/hash.h"
#include "ibrflow/jobs.h"
#include "test_util.h"
#include "testnodes.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

using namespace ibrflow;

namespace {

Graph items_graph(int n, const std::filesystem::path& base, const std::string& extra = "") {
  return test::graph_from(R"({"ibrflow_graph": 1, "id": "items",
    "nodes": {"n": {"type": "test.const", "params": {"value": )" +
                              std::to_string(n) + R"(}},
              "sq": {"type": "test.items", "params": {"fail_item": 4, "fail_marker": "fail.flag")" +
                              extra +
                              R"(}}},
    "links": ["n.out -> sq.n"]})",
                          base);
}

// Every file of an artifact but its manifest (whose meta holds the producer
// record, which names the run), by content.
std::map<std::string, std::string> contents(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  const Artifact a = Artifact::open(dir);
  for (const auto& [rel, info] : a.files()) out[rel] = info.second;
  return out;
}

struct Chunks : ::testing::Test {
  test::TempDir tmp;
  Registry reg = test::test_registry();
};

}  // namespace

TEST_F(Chunks, PlanCoversEveryItemOnceAndKeysDiffer) {
  const auto c = plan_chunks(10, 3);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[3].begin, 9);
  EXPECT_EQ(c[3].end, 10);
  for (const auto& r : c) EXPECT_EQ(r.count, 4);
  EXPECT_EQ(plan_chunks(0, 3).size(), 1u) << "no items: one empty chunk, so the node still runs and merges";
  EXPECT_EQ(plan_chunks(5, 0).size(), 5u) << "a size of 0 is taken as 1";
  EXPECT_NE(chunk_key("k", c[0]), chunk_key("k", c[1]));
  EXPECT_NE(chunk_key("k", c[0]), chunk_key("j", c[0]));
}

TEST_F(Chunks, AChunkedRunEqualsTheWholeRunAndOnlyAFailedChunkIsComputedAgain) {
  Cache whole_cache(tmp / "whole"), chunk_cache(tmp / "chunked");
  const Graph g = items_graph(10, tmp.path());
  RunResult whole = Executor(reg, whole_cache).run(g, {});
  ASSERT_TRUE(whole.ok()) << whole.find("sq")->error;
  EXPECT_EQ(testnodes::read_value(whole.find("sq")->outputs.at("out")), 285);
  RunOptions o;
  o.chunk_size = 3;
  const int before = testnodes::item_count();
  RunResult chunked = Executor(reg, chunk_cache).run(g, o);
  ASSERT_TRUE(chunked.ok()) << chunked.find("sq")->error;
  EXPECT_EQ(testnodes::item_count() - before, 10) << "every item once";
  EXPECT_EQ(contents(chunked.find("sq")->outputs.at("out")), contents(whole.find("sq")->outputs.at("out")));
  EXPECT_EQ(chunked.find("sq")->key, whole.find("sq")->key) << "splitting does not change the node's entry";
  const json prod = Artifact::open(chunked.find("sq")->outputs.at("out")).meta().at("producer");
  EXPECT_EQ(prod.at("chunks").at("count"), 4);
  // A chunk that fails fails the node; the other chunks stay in the cache.
  write_file_atomic(tmp / "fail.flag", "x");
  Cache c2(tmp / "again");
  const int b2 = testnodes::item_count();
  RunResult failed = Executor(reg, c2).run(g, o);
  EXPECT_FALSE(failed.ok());
  EXPECT_NE(failed.find("sq")->error.find("chunk 1 of 4"), std::string::npos) << failed.find("sq")->error;
  EXPECT_NE(failed.find("sq")->error.find("item 4 fails"), std::string::npos);
  EXPECT_FALSE(c2.lookup("test.items", failed.find("sq")->key)) << "no merged entry";
  EXPECT_EQ(testnodes::item_count() - b2, 7 + 2) << "chunks 0, 2, 3 whole (3 + 3 + 1), chunk 1 up to item 4";
  std::filesystem::remove(tmp / "fail.flag");
  const int b3 = testnodes::item_count();
  RunResult fixed = Executor(reg, c2).run(g, o);
  ASSERT_TRUE(fixed.ok()) << fixed.find("sq")->error;
  EXPECT_EQ(testnodes::item_count() - b3, 3) << "only chunk 1 again";
  EXPECT_EQ(contents(fixed.find("sq")->outputs.at("out")), contents(whole.find("sq")->outputs.at("out")));
  // Run whole on a cache that has the merged entry: a hit.
  RunResult hit = Executor(reg, c2).run(g, {});
  EXPECT_TRUE(hit.find("sq")->cache_hit);
}

TEST_F(Chunks, JobsRunAChunkOrTheMergeAgainstTheCacheAndSayWhatIsMissing) {
  Cache cache(tmp / "cache");
  const Graph g = items_graph(7, tmp.path());
  JobSpec merge{"sq", JobSpec::Part::Merge};
  try {
    run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 0}, {});
    ADD_FAILURE() << "ran without its upstream";
  } catch (const JobNotReady& e) {
    EXPECT_NE(std::string(e.what()).find("'n'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(chunk_status(reg, cache, g, "sq", 0).has_value()) << "unknown until n is computed";
  ASSERT_EQ(run_job(reg, cache, g, {"n"}, {}).stats.state, NodeState::Done);
  EXPECT_EQ(chunk_status(reg, cache, g, "sq", 0)->count, 3) << "7 items in blocks of 3";
  EXPECT_EQ(chunk_status(reg, cache, g, "sq", 0)->missing, std::vector<int>({0, 1, 2}));
  EXPECT_EQ(chunk_status(reg, cache, g, "n", 0)->count, 1) << "not chunked";
  EXPECT_THROW(run_job(reg, cache, g, {"n", JobSpec::Part::Chunk, 0}, {}), GraphInvalid);
  EXPECT_THROW(run_job(reg, cache, g, {"nope"}, {}), GraphInvalid);
  for (int i : {0, 2})
    EXPECT_EQ(run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, i}, {}).stats.state, NodeState::Done);
  EXPECT_EQ(chunk_status(reg, cache, g, "sq", 0)->missing, std::vector<int>({1}));
  try {
    run_job(reg, cache, g, merge, {});
    ADD_FAILURE() << "merged with a chunk missing";
  } catch (const JobNotReady& e) {
    EXPECT_NE(std::string(e.what()).find("chunk '1' of 3"), std::string::npos) << e.what();
  }
  const JobResult past = run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 5}, {});
  EXPECT_EQ(past.stats.state, NodeState::Done);
  EXPECT_NE(past.note.find("nothing to do"), std::string::npos);
  EXPECT_EQ(run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 1}, {}).stats.state, NodeState::Done);
  EXPECT_EQ(run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 1}, {}).stats.state, NodeState::Cached);
  const JobResult m = run_job(reg, cache, g, merge, {});
  ASSERT_EQ(m.stats.state, NodeState::Done) << m.stats.error;
  EXPECT_EQ(testnodes::read_value(m.stats.outputs.at("out")), 91);
  // The whole-graph run now finds every entry.
  RunResult r = Executor(reg, cache).run(g, {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.find("sq")->cache_hit);
}

TEST_F(Chunks, AnEntryLeaseIsHeldByOneProcessAndTakenOverWhenItsHolderIsGone) {
  const auto root = tmp / "cache";
  std::string holder;
  auto a = EntryLease::try_acquire(root, "t", "k", &holder);
  ASSERT_TRUE(a);
  EXPECT_FALSE(EntryLease::try_acquire(root, "t", "k", &holder)) << "this process holds it";
  EXPECT_NE(holder.find("this process"), std::string::npos) << holder;
  EXPECT_TRUE(EntryLease::try_acquire(root, "t", "other")) << "another key is free";
  // Another process: refused while we hold it.
  const pid_t child = ::fork();
  if (child == 0) {
    std::string h;
    const bool got = static_cast<bool>(EntryLease::try_acquire(root, "t", "k", &h));
    ::_exit(got ? 1 : (h.find("pid " + std::to_string(::getppid())) != std::string::npos ? 0 : 2));
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child saw our lease, naming our pid";
  a.reset();
  EXPECT_TRUE(EntryLease::try_acquire(root, "t", "k")) << "released";
  // A lease of a dead process on this host is stale.
  write_file_atomic(root / ".leases" / "t" / "dead.json",
                    json{{"pid", 999999999}, {"host", host_name()}, {"heartbeat", 1e12}}.dump());
  EXPECT_TRUE(EntryLease::try_acquire(root, "t", "dead"));
  // One of another host with an old heartbeat is too; a fresh one is not.
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  write_file_atomic(root / ".leases" / "t" / "old.json",
                    json{{"pid", 1}, {"host", "elsewhere"}, {"heartbeat", now - 60}}.dump());
  EXPECT_TRUE(EntryLease::try_acquire(root, "t", "old"));
  write_file_atomic(root / ".leases" / "t" / "fresh.json",
                    json{{"pid", 1}, {"host", "elsewhere"}, {"heartbeat", now}}.dump());
  EXPECT_FALSE(EntryLease::try_acquire(root, "t", "fresh", &holder));
  EXPECT_NE(holder.find("elsewhere"), std::string::npos) << holder;
}

TEST_F(Chunks, TwoJobsOnOneEntryComputeItOnce) {
  Cache cache(tmp / "cache");
  const Graph g = items_graph(3, tmp.path(), R"(, "seconds": 0.3)");
  ASSERT_EQ(run_job(reg, cache, g, {"n"}, {}).stats.state, NodeState::Done);
  const int before = testnodes::item_count();
  JobResult r1, r2;
  std::thread t1([&] { r1 = run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 0}, {}); });
  std::thread t2([&] { r2 = run_job(reg, cache, g, {"sq", JobSpec::Part::Chunk, 0}, {}); });
  t1.join();
  t2.join();
  EXPECT_EQ(testnodes::item_count() - before, 3) << "one computed it, the other waited and found it";
  std::set<NodeState> states{r1.stats.state, r2.stats.state};
  EXPECT_EQ(states, (std::set<NodeState>{NodeState::Done, NodeState::Cached}));
  // A holder that never lets go: the waiter gives up after lease_wait_s, naming it.
  const Graph g5 = items_graph(5, tmp.path());
  ASSERT_EQ(run_job(reg, cache, g5, {"n"}, {}).stats.state, NodeState::Done);
  const std::string key = Executor(reg, cache).keys(g5).at("sq");
  auto held = EntryLease::try_acquire(cache.root(), "test.items@chunks", chunk_key(key, plan_chunks(5, 3)[1]));
  ASSERT_TRUE(held);
  RunOptions o;
  o.lease_wait_s = 0.3;
  const JobResult w = run_job(reg, cache, g5, {"sq", JobSpec::Part::Chunk, 1}, o);
  EXPECT_EQ(w.stats.state, NodeState::Failed);
  EXPECT_NE(w.stats.error.find("still being computed by this process"), std::string::npos) << w.stats.error;
  EXPECT_EQ(run_job(reg, cache, g5, {"sq", JobSpec::Part::Chunk, 0}, o).stats.state, NodeState::Done)
      << "the other chunk is free";
}
