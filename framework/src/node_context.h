// Runs one node into a staging folder and commits it to the cache.
#pragma once

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/jobs.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ibrflow {

struct NodeRun {
  NodeState state = NodeState::Failed;
  bool cached = false;  // found in the cache (another process computed it meanwhile)
  std::string error;
  double wall_s = 0, cpu_s = 0, peak_rss_mb = 0, rss_growth_mb = 0;
  std::map<std::string, Artifact> outputs;
};

// The run a node runs in, for its producer record.
struct RunInfo {
  std::string run_id;
  std::string started;  // UTC, ISO 8601
};

// Runs t.run (or `body`: a chunked node's merge) into a staging folder and
// commits the outputs as entry (entry_type, key); entry_type empty: t.id.
// `chunk`: the items this run computes (NodeContext::chunk()).
struct NodeRunSpec {
  const ChunkRange* chunk = nullptr;
  const RunFn* body = nullptr;
  std::string entry_type;
  json entry_info = json::object();  // more of entry.json
  // A merge's record: its chunks' time is added to its own, and "chunks"
  // says how the work was split.
  double extra_wall_s = 0, extra_cpu_s = 0;
  json chunks;
};
NodeRun run_node(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                 const RunInfo& run, const std::map<std::string, std::vector<const Artifact*>>& inputs,
                 const CancelToken& cancel, const std::function<void(double, const std::string&)>& on_progress,
                 bool replace = false, const NodeRunSpec& spec = {});

// The entry (type, key) under its entry lease: found in the cache (unless
// `replace`), else computed by `compute`. While another process holds the
// lease, waits (up to max_wait_s), then looks again.
NodeRun leased_entry(const Cache& cache, const std::string& type, const std::string& key, bool replace,
                     const CancelToken& cancel, double max_wait_s, const std::function<NodeRun()>& compute);

// A chunked node (t.chunking): its chunks of `chunk_size` items, each an
// entry found or computed under its lease (in parallel), then the merge into
// the node's entry (type t.id, key).
NodeRun run_chunked(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                    const RunInfo& run, const std::map<std::string, std::vector<const Artifact*>>& inputs,
                    const CancelToken& cancel, const std::function<void(double, const std::string&)>& on_progress,
                    bool replace, int chunk_size, double max_wait_s);

// One chunk's entry (found, or computed under its lease), and the merge of
// every chunk's outputs (in chunk order) into the node's entry; `wall_s`
// and `cpu_s`: what the chunks cost, added to the merge's record.
NodeRun run_one_chunk(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                      const RunInfo& run, const InputMap& inputs, const CancelToken& cancel,
                      const std::function<void(double, const std::string&)>& on_progress, bool replace,
                      const ChunkRange& chunk, double max_wait_s);
NodeRun merge_chunks(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                     const RunInfo& run, const InputMap& inputs, const CancelToken& cancel,
                     const std::function<void(double, const std::string&)>& on_progress, bool replace,
                     const std::vector<std::map<std::string, Artifact>>& chunk_outputs, const ChunkRange& first,
                     double wall_s, double cpu_s, double max_wait_s);

}  // namespace ibrflow
