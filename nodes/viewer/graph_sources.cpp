#include "ibrflow/viewer/graph_sources.h"

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/validate.h"

#include <set>
#include <stdexcept>

namespace ibrflow::viewer {

std::string pick_render_node(const Graph& g, const std::optional<std::string>& wanted) {
  if (wanted) {
    if (!g.find_node(*wanted))
      throw std::runtime_error("graph '" + g.id + "' has no node '" + *wanted + "'");
    return *wanted;
  }
  const GraphNode* first = nullptr;
  for (const auto& n : g.nodes) {
    if (n.type == "ibr.render.selective") return n.id;
    if (!first && n.type.rfind("ibr.render.", 0) == 0) first = &n;
  }
  if (!first)
    throw std::runtime_error("graph '" + g.id +
                             "' has no ibr.render.* node to take the viewer's inputs from; "
                             "name one with --node");
  return first->id;
}

ViewSources resolve_sources(const Registry& reg, const SourceRequest& req) {
  Graph g = load_graph_file(req.graph);
  for (const auto& s : req.sets) apply_override(g, reg, s);
  const Validation v = validate_graph(g, reg);
  if (!v.ok())
    throw std::runtime_error("graph '" + req.graph.string() + "' is not valid:\n" + v.summary());

  ViewSources out;
  out.graph_id = g.id;
  out.render_node = pick_render_node(g, req.node);
  const GraphNode& rn = *g.find_node(out.render_node);
  out.render_type = rn.type;
  if (const NodeType* t = reg.find(rn.type)) out.render_params = resolve_params(g, rn, *t);
  // Only what feeds the render node: the viewer renders itself.
  std::map<std::string, Endpoint> feeds;
  std::set<std::string> targets;
  for (const auto& l : g.links)
    if (l.to.node == out.render_node) {
      feeds[l.to.port] = l.from;
      targets.insert(l.from.node);
    }
  if (!feeds.count("scene"))
    throw std::runtime_error("node '" + out.render_node + "' of graph '" + g.id +
                             "' has no 'scene' input linked");

  Cache cache(req.cache.empty() ? default_cache_dir() : req.cache);
  Executor ex(reg, cache);
  RunOptions o;
  o.targets.assign(targets.begin(), targets.end());
  const RunResult r = ex.run(g, o);
  for (const auto& s : r.nodes) {
    if (!s.error.empty())
      throw std::runtime_error("node '" + s.node + "' (" + s.type + ") failed: " + s.error);
    if (!s.cache_hit) out.computed.push_back(s.node);
  }
  for (const auto& [port, from] : feeds) {
    const NodeStats* s = r.find(from.node);
    if (!s || !s->outputs.count(from.port))
      throw std::runtime_error("node '" + from.node + "' gave no output '" + from.port + "'");
    out.inputs.emplace(port, Artifact::open(s->outputs.at(from.port)));
  }
  return out;
}

}  // namespace ibrflow::viewer
