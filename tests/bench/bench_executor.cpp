// Engine overhead of the executor (Google Benchmark).
//  - 1,000 trivial nodes computed from an empty cache: per-node cost of
//    planning, hashing, staging, manifest writing, commit and verification.
//  - an unchanged 50-node graph fully cached: the cost of a re-run that
//    computes nothing.
// Goals: < 1 ms per node; cached 50-node re-run < 100 ms.
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "testnodes.h"

#include <benchmark/benchmark.h>

#include <filesystem>

using namespace ibrflow;

namespace {

// A layered graph: `n` nodes, each test.add fed by the previous layer, so it
// has both long chains and parallel branches.
Graph make_graph(int n, int width) {
  Graph g;
  g.id = "bench";
  for (int i = 0; i < n; ++i) {
    GraphNode node;
    node.id = "n" + std::to_string(i);
    if (i < width) {
      node.type = "test.const";
      node.params["value"] = i;
    } else {
      node.type = "test.add";
      node.version = 2;
      g.links.push_back({{"n" + std::to_string(i - width), "out"}, {node.id, "a"}});
    }
    g.nodes.push_back(std::move(node));
  }
  return g;
}

std::filesystem::path fresh_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() / unique_name(name);
  std::filesystem::create_directories(p);
  return p;
}

void BM_Trivial1000Cold(benchmark::State& state) {
  Registry reg;
  testnodes::register_all(reg);
  const Graph g = make_graph(1000, 8);
  for (auto _ : state) {
    state.PauseTiming();
    const auto dir = fresh_dir("ibrflow-bench");
    Cache cache(dir);
    Executor ex(reg, cache);
    state.ResumeTiming();
    auto r = ex.run(g, {});
    if (!r.ok()) state.SkipWithError("run failed");
    state.PauseTiming();
    std::filesystem::remove_all(dir);
    state.ResumeTiming();
  }
  // Shown as time per node (e.g. "460us").
  state.counters["per_node"] =
      benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Trivial1000Cold)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_Cached50(benchmark::State& state) {
  Registry reg;
  testnodes::register_all(reg);
  const Graph g = make_graph(50, 5);
  const auto dir = fresh_dir("ibrflow-bench");
  Cache cache(dir);
  Executor ex(reg, cache);
  ex.run(g, {});
  for (auto _ : state) {
    auto r = ex.run(g, {});
    for (const auto& n : r.nodes)
      if (!n.cache_hit) state.SkipWithError("cached re-run computed a node");
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Cached50)->Unit(benchmark::kMillisecond)->UseRealTime();

// Every node a sink, so the re-run looks up and verifies all 50 entries:
// the worst case of a fully cached 50-node graph.
void BM_Cached50AllSinks(benchmark::State& state) {
  Registry reg;
  testnodes::register_all(reg);
  const Graph g = make_graph(50, 50);
  const auto dir = fresh_dir("ibrflow-bench");
  Cache cache(dir);
  Executor ex(reg, cache);
  ex.run(g, {});
  for (auto _ : state) benchmark::DoNotOptimize(ex.run(g, {}));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Cached50AllSinks)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
