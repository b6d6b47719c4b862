// Checks a graph against the loaded node types, and upgrades old node versions.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <optional>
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
// required input, sweep naming an unknown node/param/input or holding a value
// the param refuses (see check_sweep). Nodes of unknown type are kept untouched as placeholders.
Validation validate_graph(Graph& g, const Registry& reg);

// Sets "node.param=value" or "input=value" (value parsed as JSON, else taken
// as a string); throws std::invalid_argument naming what is unknown.
void apply_override(Graph& g, const Registry& reg, const std::string& assignment);

// The knobs below take a target: "node.param" or a graph input's name.

// A value from command-line text, as --set reads it: JSON, else the text; the
// text itself for string, path and enum targets that the JSON does not make a
// string. Throws std::invalid_argument naming an unknown node, param or input.
json param_value_from_text(const Graph& g, const Registry& reg, const std::string& target, const std::string& text);
// What is wrong with setting `target` to `value`: an unknown node, param or
// input, or a value the param's spec refuses (for a graph input: any param it
// feeds refuses); nullopt when fine.
std::optional<std::string> check_param_value(const Graph& g, const Registry& reg, const std::string& target,
                                             const json& value);
// Sets `target` to `value` after check_param_value; throws
// std::invalid_argument with its message.
void set_param_value(Graph& g, const Registry& reg, const std::string& target, const json& value);
// One message per problem of a sweep: no values, unknown target, and each
// value check_param_value refuses ("sweep 'n': value 9 for 'a.p': ...").
std::vector<std::string> check_sweep(const Graph& g, const Registry& reg, const GraphSweep& s);

// Effective params of a node: defaults, then the file's values, with graph
// inputs substituted. Assumes the graph validated.
json resolve_params(const Graph& g, const GraphNode& n, const NodeType& t);

}  // namespace ibrflow
