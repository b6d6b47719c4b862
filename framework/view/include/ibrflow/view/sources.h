// What a view is built from: the inputs of a node in a graph, computed (or
// found in the cache) by the same executor and cache as `ibrflow run`, so
// `ibrflow view GRAPH` after `ibrflow run GRAPH` opens at once, and before it
// computes what is missing.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow/view.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::view {

struct SourceRequest {
  std::filesystem::path graph;
  std::filesystem::path cache;      // empty: default_cache_dir()
  std::vector<std::string> sets;    // "node.param=value" / "input=value"
  std::optional<std::string> node;  // default: pick_view_node
};

struct ViewSources {
  std::string graph_id;
  ViewRequest request;                // node, type, inputs, resolved params
  std::vector<std::string> computed;  // nodes that ran (not cached)
};

// Throws std::runtime_error naming the graph, node or port: invalid graph, a
// node whose type has no view, a needed node failing.
ViewSources resolve_sources(const Registry& reg, const SourceRequest& req);

// The node a graph shows: `wanted` (which must have a view), else the node
// with a view that depends on the most other nodes (the end of the
// pipeline), the first in file order on a tie.
std::string pick_view_node(const Graph& g, const Registry& reg, const std::optional<std::string>& wanted);

}  // namespace ibrflow::view
