// Runs one node into a staging folder and commits it to the cache.
#pragma once

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ibrflow {

struct NodeRun {
  NodeState state = NodeState::Failed;
  std::string error;
  double wall_s = 0, cpu_s = 0, peak_rss_mb = 0, rss_growth_mb = 0;
  std::map<std::string, Artifact> outputs;
};

// The run a node runs in, for its producer record.
struct RunInfo {
  std::string run_id;
  std::string started;  // UTC, ISO 8601
};

NodeRun run_node(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                 const RunInfo& run, const std::map<std::string, std::vector<const Artifact*>>& inputs,
                 const CancelToken& cancel, const std::function<void(double, const std::string&)>& on_progress,
                 bool replace = false);

}  // namespace ibrflow
