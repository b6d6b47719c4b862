// Demand-driven, cached, parallel execution of a validated graph.
#pragma once

#include "ibrflow/cache.h"
#include "ibrflow/graph.h"
#include "ibrflow/node.h"
#include "ibrflow/registry.h"

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace ibrflow {

enum class NodeState { Pending, Cached, Running, Done, Failed, Skipped, Cancelled };
std::string_view to_string(NodeState s);

struct NodeStats {
  std::string node;
  std::string type;
  std::string key;
  NodeState state = NodeState::Pending;
  bool cache_hit = false;
  double wall_s = 0;
  double cpu_s = 0;          // CPU time of the node's thread and the TBB work it spawned
  double peak_rss_mb = 0;    // process high-water mark when the node ended
  double rss_growth_mb = 0;  // how much the high-water mark rose while it ran
  std::string error;
  std::map<std::string, fs::path> outputs;  // port -> artifact folder
};

struct RunOptions {
  std::vector<std::string> targets;  // node ids; empty = every node
  std::set<std::string> force;       // recompute these even if cached
  int jobs = 0;                      // 0 = all cores
  bool force_unlock = false;
  CancelToken* cancel = nullptr;  // optional external token (Ctrl-C)
  // Every producer record of the run carries it; empty: a new one. A sweep
  // passes one id to all its configurations, so they count as one run.
  std::string run_id;
  // Timed nodes (NodeType::timed) whose cache entry another run made are run
  // again, with everything they feed: their figures then all come from this run.
  bool retime = false;
  // Chunked nodes (NodeType::chunking) run in chunks of this many items,
  // each a cache entry, merged when all are done; 0: each runs whole (in one
  // process its own parallel loops already use every core).
  int chunk_size = 0;
  // Wait at most this long for another process that computes an entry this
  // run needs (its entry lease); then fail the node, naming the holder.
  double lease_wait_s = 24 * 3600;
};

struct RunEvent {
  enum class Kind { Started, Progress, Finished } kind;
  const NodeStats* stats;
  double fraction = 0;
  std::string message;
};
using EventFn = std::function<void(const RunEvent&)>;

struct RunResult {
  std::vector<NodeStats> nodes;  // the nodes the targets needed, topological order
  bool ok() const;
  bool cancelled = false;
  double wall_s = 0;
  std::string run_id;
  json to_json(const Graph& g) const;  // the run report
  const NodeStats* find(const std::string& node) const;
};

// Thrown before anything runs: invalid graph, placeholder node, bad target.
struct GraphInvalid : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Executor {
 public:
  Executor(const Registry& reg, Cache& cache) : reg_(reg), cache_(cache) {}
  // The graph must have passed validate_graph. Throws GraphInvalid or
  // CacheLocked before any node runs; node failures are reported in the result.
  RunResult run(const Graph& g, const RunOptions& opt, const EventFn& on_event = {});

  // Cache keys of every node (in topological order), for inspection and tests.
  std::map<std::string, std::string> keys(const Graph& g) const;

 private:
  const Registry& reg_;
  Cache& cache_;
};

}  // namespace ibrflow
