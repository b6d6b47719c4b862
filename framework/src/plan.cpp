#include "plan.h"

#include "ibrflow/hash.h"
#include "ibrflow/validate.h"

#include <algorithm>
#include <deque>

namespace ibrflow {
namespace {

// An input file's content, and that of the files it names (by their names
// relative to it, so a project hashes alike wherever it lives); a missing
// reference counts as missing, so creating it later changes the key.
std::string hash_input(const fs::path& path, const ParamSpec::References& refs, const StopFn& stop) {
  std::error_code ec;
  if (!refs || fs::is_directory(path, ec)) return sha256_tree(path, stop);
  Sha256 h;
  h.update(sha256_file(path, stop));
  for (const fs::path& r : refs(path)) {
    // A named FIFO or device is refused here (sha256_file names it), before
    // a mesh loader could block on it.
    std::error_code re;
    const bool present = fs::exists(r, re);
    h.update("\nref " + r.lexically_relative(path.parent_path()).generic_string() + "=" +
             (present ? sha256_file(r, stop) : std::string("missing")));
  }
  return h.hex();
}

}  // namespace

Plan make_plan(const Graph& g, const Registry& reg) {
  Plan p;
  std::map<std::string, int> indeg;
  for (const auto& n : g.nodes) {
    const NodeType* t = reg.find(n.type);
    if (!t)
      throw GraphInvalid("node '" + n.id + "' is a placeholder for unknown type '" + n.type +
                         "': the graph cannot run until its plugin is loaded (" + reg.describe_sources() + ")");
    p.types[n.id] = t;
    indeg[n.id] = 0;
  }
  for (const auto& l : g.links) {
    p.in_links[l.to.node].push_back(&l);
    p.downstream[l.from.node].push_back(l.to.node);
    ++indeg[l.to.node];
  }
  std::deque<const GraphNode*> ready;
  for (const auto& n : g.nodes)
    if (indeg[n.id] == 0) ready.push_back(&n);
  while (!ready.empty()) {
    const GraphNode* n = ready.front();
    ready.pop_front();
    p.order.push_back(n);
    if (auto it = p.downstream.find(n->id); it != p.downstream.end())
      for (const auto& d : it->second)
        if (--indeg[d] == 0) ready.push_back(g.find_node(d));
  }
  if (p.order.size() != g.nodes.size()) throw GraphInvalid("graph has a cycle");
  return p;
}

// Keys of the nodes in `only` (every node when null); ancestors come first in
// topological order, so their keys are ready when a node needs them.
std::map<std::string, std::string> compute_keys(const Graph& g, const Plan& p, const std::set<std::string>* only,
                                                const StopFn& stop) {
  std::map<std::string, std::string> keys;
  for (const GraphNode* n : p.order) {
    if (only && !only->count(n->id)) continue;
    const NodeType& t = *p.types.at(n->id);
    json params;
    try {
      params = resolve_params(g, *n, t);
    } catch (const std::exception& e) {
      throw GraphInvalid(e.what());
    }
    Sha256 h;
    h.update("ibrflow-key-1\ntype=" + t.id + "\nversion=" + std::to_string(t.version) + "\n");
    std::vector<const ParamSpec*> specs;
    for (const auto& s : t.params) specs.push_back(&s);
    std::sort(specs.begin(), specs.end(), [](auto* a, auto* b) { return a->name < b->name; });
    for (const ParamSpec* s : specs) {
      if (!s->invalidates) continue;
      const json& v = params.at(s->name);
      std::string text;
      if (s->kind == ParamKind::Path || s->path_list) {
        if (s->kind == ParamKind::Path && !s->path_is_input) continue;  // where to write, not what
        const std::vector<std::string> files =
            s->path_list ? split_path_list(v.get<std::string>()) : std::vector<std::string>{v.get<std::string>()};
        text = files.empty() || files.front().empty() ? "none" : "content:";
        for (const auto& rel : files) {
          if (rel.empty()) continue;
          const fs::path path = fs::path(rel).is_absolute() ? fs::path(rel) : g.base_dir / rel;
          try {
            text += hash_input(path, s->references, stop) + ";";
          } catch (const Cancelled&) {
            throw;
          } catch (const std::exception& e) {
            throw GraphInvalid("node '" + n->id + "': param '" + s->name + "': " + e.what());
          }
        }
      } else {
        text = canonical_param(*s, v);
      }
      h.update("param " + s->name + "=" + text + "\n");
    }
    auto links = p.in_links.count(n->id) ? p.in_links.at(n->id) : std::vector<const Link*>{};
    for (const Link* l : links)  // file order is link order for multi inputs
      h.update("input " + l->to.port + "<-" + keys.at(l->from.node) + "." + l->from.port + "\n");
    keys[n->id] = h.hex();
  }
  return keys;
}

std::set<std::string> ancestors_of(const Plan& p, const std::vector<std::string>& targets) {
  std::set<std::string> needed;
  for (std::vector<std::string> up(targets); !up.empty();) {
    const std::string id = up.back();
    up.pop_back();
    if (!needed.insert(id).second) continue;
    if (auto it = p.in_links.find(id); it != p.in_links.end())
      for (const Link* l : it->second) up.push_back(l->from.node);
  }
  return needed;
}

}  // namespace ibrflow
