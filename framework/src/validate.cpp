#include "ibrflow/validate.h"

#include "ibrflow/fsutil.h"

#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace ibrflow {

bool Validation::ok() const {
  for (const auto& d : diagnostics)
    if (d.level == Diagnostic::Level::Error) return false;
  return true;
}

std::string Validation::summary() const {
  std::string s;
  for (const auto& d : diagnostics)
    s += std::string(d.level == Diagnostic::Level::Error ? "error: " : "warning: ") +
         (d.node.empty() ? "" : "node '" + d.node + "': ") + d.message + "\n";
  return s;
}

namespace {

bool is_input_ref(const json& v) {
  return v.is_object() && v.size() == 1 && v.contains("input") && v["input"].is_string();
}

void check_params(const Graph& g, GraphNode& n, const NodeType& t, Validation& out) {
  auto err = [&](std::string m) { out.diagnostics.push_back({Diagnostic::Level::Error, n.id, m}); };
  for (const auto& [name, v] : n.params.items()) {
    const ParamSpec* spec = t.find_param(name);
    if (!spec) {
      std::string known;
      for (const auto& p : t.params) known += (known.empty() ? "" : ", ") + p.name;
      err("unknown param '" + printable(name) + "' for type '" + t.id +
          "' (known: " + (known.empty() ? "none" : known) + ")");
      continue;
    }
    if (is_input_ref(v)) {
      const std::string in = v["input"].get<std::string>();
      const GraphInput* gi = g.find_input(in);
      if (!gi) {
        err("param '" + name + "' refers to unknown graph input '" + printable(in) + "'");
        continue;
      }
      if (!gi->default_value.is_null())
        if (auto e = check_param(*spec, gi->default_value)) err("graph input '" + in + "' feeds " + *e);
      continue;
    }
    if (auto e = check_param(*spec, v)) err(*e);
  }
}

// Names that sweep.csv uses for its own columns.
bool reserved_sweep_name(const std::string& n) { return n == "index" || n == "ok" || n == "wall_s"; }

void check_sweeps(const Graph& g, const Registry& reg, Validation& out) {
  std::map<std::string, std::string> by_param;
  for (const auto& s : g.sweeps) {
    auto err = [&](std::string m) { out.diagnostics.push_back({Diagnostic::Level::Error, "", m}); };
    if (reserved_sweep_name(s.name))
      err("sweep '" + s.name + "': the name is taken by a sweep.csv column (index, ok, wall_s)");
    for (auto& m : check_sweep(g, reg, s)) err(std::move(m));
    const auto [it, fresh] = by_param.emplace(s.param, s.name);
    if (!fresh) err("sweeps '" + it->second + "' and '" + s.name + "' both set '" + s.param + "'");
  }
}

}  // namespace

Validation validate_graph(Graph& g, const Registry& reg) {
  Validation out;
  auto err = [&](const std::string& node, std::string m) {
    out.diagnostics.push_back({Diagnostic::Level::Error, node, std::move(m)});
  };

  std::map<std::string, const NodeType*> types;  // known nodes only
  // The file parser refuses duplicate keys; graphs built in code are checked here.
  std::set<std::string> ids;
  for (const auto& n : g.nodes)
    if (!ids.insert(n.id).second) err(n.id, "duplicate node id '" + printable(n.id) + "'");
  for (auto& n : g.nodes) {
    const NodeType* t = reg.find(n.type);
    if (!t) {
      err(n.id,
          "unknown node type '" + printable(n.type) + "' (kept as a placeholder; " + reg.describe_sources() + ")");
      continue;
    }
    if (n.version > t->version) {
      err(n.id, "saved with version " + std::to_string(n.version) + " of '" + n.type +
                    "', newer than the loaded plugin '" + t->plugin + "' (version " + std::to_string(t->version) +
                    "); update the plugin");
      continue;
    }
    if (n.version < t->version) {
      if (t->upgrade) {
        try {
          t->upgrade(n.params, n.version);
          n.version = t->version;
        } catch (const std::exception& e) {
          err(n.id, "upgrade of '" + n.type + "' from version " + std::to_string(n.version) + " failed: " + e.what());
          continue;
        }
      } else {
        out.diagnostics.push_back({Diagnostic::Level::Warning, n.id,
                                   "saved with version " + std::to_string(n.version) + " of '" + n.type +
                                       "'; loaded as version " + std::to_string(t->version) + " (no upgrade needed)"});
        n.version = t->version;
      }
    }
    types[n.id] = t;
    check_params(g, n, *t, out);
  }

  for (const auto& in : g.inputs)
    if (in.default_value.is_null())
      out.diagnostics.push_back({Diagnostic::Level::Warning, "",
                                 "graph input '" + in.name + "' has no value; set it with --set " + in.name + "=..."});

  // Links: endpoints exist, types match, one link per non-multi input.
  std::map<std::pair<std::string, std::string>, int> fan_in;
  std::set<std::pair<std::string, std::string>> linked;
  std::map<std::string, std::set<std::string>> edges;
  for (const auto& l : g.links) {
    const std::string ls = "link '" + printable(to_string(l)) + "'";
    const GraphNode* a = g.find_node(l.from.node);
    const GraphNode* b = g.find_node(l.to.node);
    if (!a) err("", ls + ": unknown node '" + l.from.node + "'");
    if (!b) err("", ls + ": unknown node '" + l.to.node + "'");
    if (!a || !b) continue;
    edges[a->id].insert(b->id);
    // A link from a placeholder still links the input: only the placeholder
    // is wrong, not the node it feeds.
    linked.insert({b->id, l.to.port});
    auto ta = types.find(a->id), tb = types.find(b->id);
    if (ta == types.end() || tb == types.end()) continue;  // placeholder: already reported
    const PortSpec* out_port = ta->second->find_output(l.from.port);
    const PortSpec* in_port = tb->second->find_input(l.to.port);
    if (!out_port) err(a->id, ls + ": unknown output port '" + printable(l.from.port) + "' of type '" + a->type + "'");
    if (!in_port) err(b->id, ls + ": unknown input port '" + printable(l.to.port) + "' of type '" + b->type + "'");
    if (!out_port || !in_port) continue;
    if (out_port->type != in_port->type)
      err(b->id, ls + ": incompatible types, output '" + l.from.port + "' is " +
                     std::string(to_string(out_port->type)) + " but input '" + l.to.port + "' takes " +
                     std::string(to_string(in_port->type)));
    if (++fan_in[{b->id, l.to.port}] == 2 && !in_port->multi)
      err(b->id, "input '" + l.to.port + "' has more than one link but takes one");
  }

  for (const auto& [id, t] : types)
    for (const auto& p : t->inputs)
      if (p.required && !linked.count({id, p.name}))
        err(id, "required input '" + p.name + "' (" + std::string(to_string(p.type)) + ") is not linked");

  for (const auto& e : g.exports)
    if (!g.find_node(e)) err("", "exports: no node '" + e + "' in the graph");
  check_sweeps(g, reg, out);

  // Cycles: DFS with colours; report the nodes on the first cycle found.
  std::map<std::string, int> colour;
  std::vector<std::string> stack;
  std::function<bool(const std::string&)> dfs = [&](const std::string& u) {
    colour[u] = 1;
    stack.push_back(u);
    for (const auto& v : edges[u]) {
      if (colour[v] == 1) {
        std::string cyc;
        bool on = false;
        for (const auto& s : stack) {
          if (s == v) on = true;
          if (on) cyc += s + " -> ";
        }
        err("", "cycle: " + cyc + v);
        return true;
      }
      if (colour[v] == 0 && dfs(v)) return true;
    }
    stack.pop_back();
    colour[u] = 2;
    return false;
  };
  for (const auto& n : g.nodes)
    if (colour[n.id] == 0 && dfs(n.id)) break;
  return out;
}

json resolve_params(const Graph& g, const GraphNode& n, const NodeType& t) {
  json p = t.default_params();
  for (const auto& [k, v] : n.params.items()) {
    if (is_input_ref(v)) {
      const GraphInput* gi = g.find_input(v["input"].get<std::string>());
      if (gi && !gi->default_value.is_null()) p[k] = gi->default_value;
      if (gi && gi->default_value.is_null())
        throw std::invalid_argument("node '" + n.id + "': graph input '" + gi->name +
                                    "' has no value; set it with --set " + gi->name + "=...");
    } else {
      p[k] = v;
    }
  }
  return p;
}

namespace {

// What the left side of an assignment names: a graph input, or a node param.
struct Target {
  const GraphInput* input = nullptr;
  const GraphNode* node = nullptr;
  const ParamSpec* spec = nullptr;
};

// Throws std::invalid_argument naming the unknown input, node or param.
Target locate(const Graph& g, const Registry& reg, const std::string& target) {
  const auto dot = target.find('.');
  if (dot == std::string::npos) {
    if (const GraphInput* in = g.find_input(target)) return {in, nullptr, nullptr};
    std::string known;
    for (const auto& in : g.inputs) known += (known.empty() ? "" : ", ") + in.name;
    throw std::invalid_argument("unknown graph input '" + target + "' (inputs: " + (known.empty() ? "none" : known) +
                                ")");
  }
  const std::string node = target.substr(0, dot), param = target.substr(dot + 1);
  const GraphNode* n = g.find_node(node);
  if (!n) throw std::invalid_argument("unknown node '" + node + "'");
  const NodeType* t = reg.find(n->type);
  if (!t) throw std::invalid_argument("node '" + node + "' has unknown type '" + n->type + "'");
  const ParamSpec* s = t->find_param(param);
  if (!s) throw std::invalid_argument("node '" + node + "' (" + n->type + ") has no param '" + param + "'");
  return {nullptr, n, s};
}

bool takes_text(ParamKind k) { return k == ParamKind::String || k == ParamKind::Path || k == ParamKind::Enum; }

// The value for `t` from command-line text: JSON, else the text; always the
// text for string-like targets, so `--set name=1` sets the string "1".
json value_from_text(const Target& t, const std::string& text) {
  json value;
  try {
    value = json::parse(text);
  } catch (const json::exception&) {
    return text;  // bare words are strings: --set scene=/data/castle
  }
  if (takes_text(t.spec ? t.spec->kind : t.input->kind) && !value.is_string()) return text;
  return value;
}

// A graph input's value is checked against every param that takes it.
std::optional<std::string> check_input_value(const Graph& g, const Registry& reg, const GraphInput& in,
                                             const json& value) {
  for (const auto& n : g.nodes) {
    const NodeType* t = reg.find(n.type);
    if (!t) continue;
    for (const auto& [name, v] : n.params.items()) {
      if (!is_input_ref(v) || v["input"].get<std::string>() != in.name) continue;
      if (const ParamSpec* spec = t->find_param(name))
        if (auto e = check_param(*spec, value)) return "graph input '" + in.name + "' feeds node '" + n.id + "': " + *e;
    }
  }
  return std::nullopt;
}

std::optional<std::string> check_target_value(const Graph& g, const Registry& reg, const Target& t, const json& value) {
  if (t.input) return check_input_value(g, reg, *t.input, value);
  return check_param(*t.spec, value);
}

void assign(Graph& g, const Target& t, const std::string& target, const json& value) {
  if (t.input) {
    for (auto& in : g.inputs)
      if (in.name == target) in.default_value = value;
    return;
  }
  g.find_node(t.node->id)->params[t.spec->name] = value;
}

}  // namespace

json param_value_from_text(const Graph& g, const Registry& reg, const std::string& target, const std::string& text) {
  return value_from_text(locate(g, reg, target), text);
}

std::optional<std::string> check_param_value(const Graph& g, const Registry& reg, const std::string& target,
                                             const json& value) {
  try {
    return check_target_value(g, reg, locate(g, reg, target), value);
  } catch (const std::invalid_argument& e) {
    return std::string(e.what());
  }
}

void set_param_value(Graph& g, const Registry& reg, const std::string& target, const json& value) {
  const Target t = locate(g, reg, target);
  if (auto e = check_target_value(g, reg, t, value)) throw std::invalid_argument(*e);
  assign(g, t, target, value);
}

std::vector<std::string> check_sweep(const Graph& g, const Registry& reg, const GraphSweep& s) {
  const std::string where = "sweep '" + s.name + "': ";
  std::vector<std::string> out;
  if (s.values.empty()) out.push_back(where + "no values for '" + s.param + "'");
  Target t;
  try {
    t = locate(g, reg, s.param);
  } catch (const std::invalid_argument& e) {
    out.push_back(where + "'" + s.param + "': " + e.what());
    return out;
  }
  for (const auto& v : s.values)
    if (auto e = check_target_value(g, reg, t, v))
      out.push_back(where + "value " + v.dump() + " for '" + s.param + "': " + *e);
  return out;
}

void apply_override(Graph& g, const Registry& reg, const std::string& a) {
  const auto eq = a.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--set '" + a + "': expected node.param=value or input=value");
  const std::string lhs = a.substr(0, eq), rhs = a.substr(eq + 1);
  try {
    const Target t = locate(g, reg, lhs);
    const json value = value_from_text(t, rhs);
    // A bad value is a usage error (exit 1) whether it names a param or a
    // graph input, so an input is checked here against the params it feeds.
    if (auto e = check_target_value(g, reg, t, value)) throw std::invalid_argument(*e);
    assign(g, t, lhs, value);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("--set '" + a + "': " + e.what());
  }
}

}  // namespace ibrflow
