#include "ibrflow/view/sources.h"

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/validate.h"

#include <functional>
#include <map>
#include <set>
#include <stdexcept>

namespace ibrflow::view {
namespace {

bool has_view(const Graph& g, const Registry& reg, const std::string& node) {
  const GraphNode* n = g.find_node(node);
  const NodeType* t = n ? reg.find(n->type) : nullptr;
  return t && t->view;
}

// Every node upstream of `node` (links followed backwards).
std::size_t upstream_count(const Graph& g, const std::string& node) {
  std::set<std::string> seen;
  std::function<void(const std::string&)> visit = [&](const std::string& n) {
    for (const auto& l : g.links)
      if (l.to.node == n && seen.insert(l.from.node).second) visit(l.from.node);
  };
  visit(node);
  return seen.size();
}

}  // namespace

std::string pick_view_node(const Graph& g, const Registry& reg, const std::optional<std::string>& wanted) {
  if (wanted) {
    const GraphNode* n = g.find_node(*wanted);
    if (!n) throw std::runtime_error("graph '" + g.id + "' has no node '" + *wanted + "'");
    if (!has_view(g, reg, *wanted))
      throw std::runtime_error("node '" + *wanted + "' (" + n->type + ") of graph '" + g.id +
                               "' has no interactive view");
    return *wanted;
  }
  std::string best;
  std::size_t best_up = 0;
  for (const auto& n : g.nodes) {
    if (!has_view(g, reg, n.id)) continue;
    const std::size_t up = upstream_count(g, n.id);
    if (best.empty() || up > best_up) {
      best = n.id;
      best_up = up;
    }
  }
  if (best.empty())
    throw std::runtime_error("graph '" + g.id +
                             "' has no node with an interactive view (`ibrflow nodes` "
                             "marks the node types that have one)");
  return best;
}

ViewSources resolve_sources(const Registry& reg, const SourceRequest& req) {
  Graph g = load_graph_file(req.graph);
  for (const auto& s : req.sets) apply_override(g, reg, s);
  const Validation v = validate_graph(g, reg);
  if (!v.ok()) throw std::runtime_error("graph '" + req.graph.string() + "' is not valid:\n" + v.summary());

  ViewSources out;
  out.graph_id = g.id;
  ViewRequest& vr = out.request;
  vr.node = pick_view_node(g, reg, req.node);
  const GraphNode& node = *g.find_node(vr.node);
  vr.type = node.type;
  vr.params = resolve_params(g, node, *reg.find(node.type));
  // Only what feeds the node: the view renders itself.
  std::map<std::string, Endpoint> feeds;
  std::set<std::string> targets;
  for (const auto& l : g.links)
    if (l.to.node == vr.node) {
      feeds[l.to.port] = l.from;
      targets.insert(l.from.node);
    }
  if (!targets.empty()) {
    Cache cache(req.cache.empty() ? default_cache_dir() : req.cache);
    Executor ex(reg, cache);
    RunOptions o;
    o.targets.assign(targets.begin(), targets.end());
    const RunResult r = ex.run(g, o);
    for (const auto& s : r.nodes) {
      if (!s.error.empty()) throw std::runtime_error("node '" + s.node + "' (" + s.type + ") failed: " + s.error);
      if (!s.cache_hit) out.computed.push_back(s.node);
    }
    for (const auto& [port, from] : feeds) {
      const NodeStats* s = r.find(from.node);
      if (!s || !s->outputs.count(from.port))
        throw std::runtime_error("node '" + from.node + "' gave no output '" + from.port + "'");
      vr.inputs.emplace(port, Artifact::open(s->outputs.at(from.port)));
    }
  }
  return out;
}

}  // namespace ibrflow::view
