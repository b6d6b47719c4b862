// The executor's view of a graph: nodes in topological order with their
// types and links, and every node's cache key. Shared by the executor and
// the single-job runner of cluster jobs (ibrflow run-chunk).
#pragma once

#include "ibrflow/executor.h"
#include "ibrflow/hash.h"

#include <map>
#include <set>
#include <string>
#include <vector>

namespace ibrflow {

struct Plan {
  std::vector<const GraphNode*> order;  // topological
  std::map<std::string, const NodeType*> types;
  std::map<std::string, std::vector<const Link*>> in_links;  // node -> links into it
  std::map<std::string, std::vector<std::string>> downstream;
};

// Throws GraphInvalid for a placeholder node or a cycle.
Plan make_plan(const Graph& g, const Registry& reg);

// Keys of the nodes in `only` (every node when null); ancestors come first in
// topological order, so their keys are ready when a node needs them.
std::map<std::string, std::string> compute_keys(const Graph& g, const Plan& p,
                                                const std::set<std::string>* only = nullptr, const StopFn& stop = {});

// The targets and every node they need.
std::set<std::string> ancestors_of(const Plan& p, const std::vector<std::string>& targets);

}  // namespace ibrflow
