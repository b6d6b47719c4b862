// Checks a graph against the loaded node types, and upgrades old node versions.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <string>
#include <vector>

namespace ibrflow {

struct Diagnostic {
  enum class Level { Error, Warning } level = Level::Error;
  std::string node;     // empty for graph-level problems
  std::string message;  // names the offending node / port / param / value
};

struct Validation {
  std::vector<Diagnostic> diagnostics;
  bool ok() const;
  std::string summary() const;  // one diagnostic per line
};

// Runs per-type upgrade hooks for nodes saved by an older version (in place;
// their version becomes the type's) and reports what else is wrong: unknown
// node type (with the plugin sources), newer version than loaded, unknown
// param or port, wrong param type or range, incompatible link, cycle, missing
// required input. Nodes of unknown type are kept untouched as placeholders.
Validation validate_graph(Graph& g, const Registry& reg);

// Sets "node.param=value" or "input=value" (value parsed as JSON, else taken
// as a string); throws std::invalid_argument naming what is unknown.
void apply_override(Graph& g, const Registry& reg, const std::string& assignment);

// Effective params of a node: defaults, then the file's values, with graph
// inputs substituted. Assumes the graph validated.
json resolve_params(const Graph& g, const GraphNode& n, const NodeType& t);

}  // namespace ibrflow
