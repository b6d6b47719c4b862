// The graph model and its JSON form.
//
// {
//   "ibrflow_graph": 1,                       schema version of this file
//   "id": "demo", "doc": "...",
//   "inputs": {"scene": {"kind": "path", "default": "...", "doc": "..."}},
//   "nodes": {
//     "blur": {"type": "ibr.image.blur", "version": 1,
//              "params": {"sigma": 2.0, "source": {"input": "scene"}}}
//   },
//   "links": ["gen.image -> blur.image"],
//   "sweeps": {"blur_sigma": {"param": "blur.sigma", "values": [1, 2, 4]}},
//   "ui": {"blur": {"pos": [120, 40]}}
// }
// Params hold only what the file sets; defaults come from the node type.
// A param may take a graph input's value with {"input": "<name>"}.
#pragma once

#include "ibrflow/params.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow {

inline constexpr int kGraphSchema = 1;
// Graph files are text a person edits; anything larger is not one (and
// /dev/zero named as a graph must not be read until memory runs out).
inline constexpr std::uintmax_t kMaxGraphFileBytes = std::uintmax_t(64) << 20;

struct GraphInput {
  std::string name;
  ParamKind kind = ParamKind::String;
  json default_value;
  std::string doc;
};

struct GraphNode {
  std::string id;
  std::string type;
  int version = 1;
  json params = json::object();
};

struct Endpoint {
  std::string node;
  std::string port;
  bool operator==(const Endpoint&) const = default;
};

struct Link {
  Endpoint from;  // an output
  Endpoint to;    // an input
  bool operator==(const Link&) const = default;
};

// One knob `ibrflow sweep` turns: a node param ("node.param") or a graph
// input ("name"), and the values it takes, one configuration each.
struct GraphSweep {
  std::string name;
  std::string param;
  std::vector<json> values;
};

struct Graph {
  std::string id;
  std::string doc;
  std::vector<GraphInput> inputs;
  std::vector<GraphNode> nodes;  // file order
  std::vector<Link> links;       // file order
  // Nodes whose outputs `ibrflow run` exports besides the sinks (intermediate
  // results a user wants to see, like Meshroom's Publish).
  std::vector<std::string> exports;
  std::vector<GraphSweep> sweeps;  // file order
  json ui = json::object();        // layout, opaque to the runtime
  std::filesystem::path base_dir;  // folder relative paths resolve against

  GraphNode* find_node(const std::string& id);
  const GraphNode* find_node(const std::string& id) const;
  const GraphInput* find_input(const std::string& name) const;
};

// Raised for a file that cannot be read as a graph at all.
struct GraphParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses the JSON form; throws GraphParseError with file, line and column on
// malformed JSON, or naming the field on a structurally wrong document.
Graph parse_graph(const std::string& text, const std::string& source_name);
Graph load_graph_file(const std::filesystem::path& file);

std::string to_string(const Link& l);  // "a.out -> b.in"
std::optional<Link> parse_link(const std::string& s);

json graph_to_json(const Graph& g);
std::string serialize_graph(const Graph& g);  // 2-space JSON + trailing newline
// Writes to a temp file in the same folder, fsyncs and renames: an existing
// file is never left half-written.
void save_graph_file(const Graph& g, const std::filesystem::path& file);

}  // namespace ibrflow
