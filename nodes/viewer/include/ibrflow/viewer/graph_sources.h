// What the viewer renders from: the inputs of a render node in a graph,
// computed (or found in the cache) by the same executor and cache as
// `ibrflow run`, so `ibrflow view GRAPH` after `ibrflow run GRAPH` opens at
// once and before it computes what is missing.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::viewer {

struct ViewSources {
  std::string graph_id;
  std::string render_node;                  // the node whose inputs these are
  std::map<std::string, Artifact> inputs;   // port -> artifact (scene, superpixels, ...)
  std::vector<std::string> computed;        // nodes that ran (not cached)
  // The render node's type and resolved params (defaults filled in, --set
  // applied): the view renders with them, as the node itself would.
  std::string render_type;
  json render_params = json::object();
};

struct SourceRequest {
  std::filesystem::path graph;
  std::filesystem::path cache;              // empty: default_cache_dir()
  std::vector<std::string> sets;            // "node.param=value" / "input=value"
  std::optional<std::string> node;          // render node id; default: the first ibr.render.* node
};

// Throws std::runtime_error with a message naming the graph, node or port:
// invalid graph, no render node, a needed node failing.
ViewSources resolve_sources(const Registry& reg, const SourceRequest& req);

// The render node a graph shows: `wanted`, else the first node whose type
// starts with "ibr.render.", preferring ibr.render.selective.
std::string pick_render_node(const Graph& g, const std::optional<std::string>& wanted);

}  // namespace ibrflow::viewer
