// `ibrflow nodes` and `ibrflow describe`: what the loaded plugins offer.
#include "cli.h"

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

namespace ibrflow::cli {
namespace {

json port_json(const PortSpec& p, bool input) {
  json j = {{"name", p.name}, {"type", std::string(to_string(p.type))}};
  // required/multi mean nothing on outputs; leaving them out avoids implying otherwise.
  if (input) {
    j["required"] = p.required;
    j["multi"] = p.multi;
  }
  j["doc"] = p.doc;
  return j;
}

json param_json(const ParamSpec& p) {
  json j = {{"name", p.name}, {"kind", std::string(to_string(p.kind))}, {"default", p.default_value}};
  if (p.min || p.max) j["range"] = json::array({p.min ? json(*p.min) : json(), p.max ? json(*p.max) : json()});
  if (!p.unit.empty()) j["unit"] = p.unit;
  if (!p.choices.empty()) j["choices"] = p.choices;
  if (p.kind == ParamKind::Path) j["path_is_input"] = p.path_is_input;
  j["invalidates"] = p.invalidates;
  if (!p.label.empty()) j["label"] = p.label;
  if (p.step > 0) j["step"] = p.step;
  if (!p.group.empty()) j["group"] = p.group;
  if (p.advanced) j["advanced"] = true;
  if (!p.enabled_if_param.empty()) j["enabled_if"] = {{"param", p.enabled_if_param}, {"values", p.enabled_if_values}};
  if (!p.strokes_over.empty()) j["strokes"] = {{"over", p.strokes_over}, {"labels", p.stroke_labels}};
  j["doc"] = p.doc;
  return j;
}

json type_json(const NodeType& t) {
  json ins = json::array(), outs = json::array(), params = json::array();
  for (const auto& p : t.inputs) ins.push_back(port_json(p, true));
  for (const auto& p : t.outputs) outs.push_back(port_json(p, false));
  for (const auto& p : t.params) params.push_back(param_json(p));
  const Resources& r = t.resources;
  return {{"id", t.id},
          {"version", t.version},
          {"label", t.label},
          {"category", t.category},
          {"plugin", t.plugin},
          {"doc", t.doc},
          {"exclusive", t.exclusive},
          {"view", static_cast<bool>(t.view)},
          {"chunked", static_cast<bool>(t.chunking)},
          {"resources", {{"cpus", r.cpus}, {"memory_gb", r.memory_gb}, {"gpus", r.gpus}, {"minutes", r.minutes}}},
          {"inputs", ins},
          {"outputs", outs},
          {"params", params}};
}

json plugin_json(const PluginStatus& p) {
  json j = {
      {"name", p.name}, {"file", p.file.string()}, {"state", p.state == PluginState::Loaded ? "loaded" : "load_error"}};
  if (p.state == PluginState::Loaded)
    j["node_types"] = p.node_types;
  else
    j["error"] = p.error;
  return j;
}

// Numbers as a person writes them: 0.05, 1e+06, not 0.050000.
std::string num(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

std::string range_text(const ParamSpec& p) {
  if (!p.min && !p.max) return "";
  return "[" + (p.min ? num(*p.min) : std::string("-inf")) + ", " + (p.max ? num(*p.max) : std::string("inf")) + "]";
}

// Column width for the longest of `names`, plus two spaces: a fixed width
// ran long names into the next column ("ground_raycastbool").
template <class T, class F>
int column(const std::vector<T>& items, F name, std::size_t at_least) {
  std::size_t w = at_least;
  for (const auto& x : items) w = std::max(w, std::string_view(name(x)).size());
  return static_cast<int>(w + 2);
}

void print_ports(std::ostream& o, const char* title, const std::vector<PortSpec>& ports, bool input) {
  if (ports.empty()) return;
  o << "    " << title << ":\n";
  const int nw = column(
      ports, [](const PortSpec& p) { return p.name; }, 12);
  const int tw = column(
      ports, [](const PortSpec& p) { return to_string(p.type); }, 10);
  for (const auto& p : ports) {
    o << "      " << std::left << std::setw(nw) << p.name << std::setw(tw) << to_string(p.type);
    if (input) o << std::setw(10) << (p.required ? "required" : "optional") << (p.multi ? "multi  " : "");
    o << p.doc << "\n";
  }
}

void print_type(std::ostream& o, const NodeType& t, bool full) {
  o << "  " << t.id << " (v" << t.version << ")";
  if (!t.doc.empty()) o << "  " << t.doc;
  o << "\n";
  if (full) {
    if (!t.label.empty()) o << "    label: " << t.label << "\n";
    if (!t.category.empty()) o << "    category: " << t.category << "\n";
    if (t.exclusive) o << "    exclusive: runs with no other node at once\n";
    if (t.view) o << "    view: interactive (ibrflow view GRAPH --node ID, or the editor's View)\n";
    const Resources& r = t.resources;
    o << "    cluster job: " << r.cpus << (r.cpus == 1 ? " CPU, " : " CPUs, ") << r.memory_gb << " GB, " << r.minutes
      << " min" << (r.gpus > 0 ? ", " + std::to_string(r.gpus) + " GPU (ibrflow submit --gpus)" : std::string())
      << (t.chunking ? "; chunked over its items" : "") << "\n";
    o << "    plugin: " << t.plugin << "\n";
  }
  print_ports(o, "inputs", t.inputs, true);
  print_ports(o, "outputs", t.outputs, false);
  if (t.params.empty()) return;
  o << "    params:\n";
  const int nw = column(
      t.params, [](const ParamSpec& p) { return p.name; }, 12);
  const int kw = column(
      t.params, [](const ParamSpec& p) { return to_string(p.kind); }, 6);
  for (const auto& p : t.params) {
    o << "      " << std::left << std::setw(nw) << p.name << std::setw(kw) << to_string(p.kind) << "default "
      << p.default_value.dump();
    if (auto r = range_text(p); !r.empty()) o << "  range " << r;
    if (!p.unit.empty()) o << "  unit " << p.unit;
    if (!p.choices.empty()) {
      o << "  choices {";
      for (std::size_t i = 0; i < p.choices.size(); ++i) o << (i ? ", " : "") << p.choices[i];
      o << "}";
    }
    if (!p.invalidates) o << "  (not in cache key)";
    if (p.advanced) o << "  (advanced)";
    if (!p.enabled_if_param.empty()) {
      o << "  (when " << p.enabled_if_param << " is";
      for (std::size_t i = 0; i < p.enabled_if_values.size(); ++i)
        o << (i ? " or " : " ") << p.enabled_if_values[i].dump();
      o << ")";
    }
    if (!p.strokes_over.empty()) {
      o << "  (strokes over " << p.strokes_over << ":";
      for (const auto& l : p.stroke_labels) o << " " << l;
      o << ")";
    }
    if (!p.doc.empty()) o << "  " << p.doc;
    o << "\n";
  }
}

}  // namespace

int cmd_nodes(const Registry& reg, const NodesOptions& opt) {
  if (opt.json) {
    json plugins = json::array(), searched = json::array(), types = json::array();
    for (const auto& p : reg.plugins()) plugins.push_back(plugin_json(p));
    for (const auto& d : reg.searched_dirs()) searched.push_back(d.string());
    for (const NodeType* t : reg.types()) types.push_back(type_json(*t));
    std::cout << json{{"plugins", plugins}, {"searched", searched}, {"node_types", types}}.dump(2) << "\n";
    return kOk;
  }
  std::map<std::string, std::vector<const NodeType*>> by_plugin;
  for (const NodeType* t : reg.types()) by_plugin[t->plugin].push_back(t);
  auto& o = std::cout;
  for (const auto& p : reg.plugins()) {
    if (p.state != PluginState::Loaded) {
      o << "plugin " << p.name << ": load error: " << p.error << "\n  file: " << p.file.string() << "\n\n";
      continue;
    }
    o << "plugin " << p.name << ": loaded, " << p.node_types.size() << " node type"
      << (p.node_types.size() == 1 ? "" : "s") << "\n  file: " << p.file.string() << "\n";
    for (const NodeType* t : by_plugin[p.name]) print_type(o, *t, false);
    by_plugin.erase(p.name);
    o << "\n";
  }
  // Types added in-process rather than by a plugin file (e.g. "builtin").
  for (const auto& [name, types] : by_plugin) {
    o << "plugin " << name << ": built in\n";
    for (const NodeType* t : types) print_type(o, *t, false);
    o << "\n";
  }
  o << "searched folders:";
  if (reg.searched_dirs().empty()) o << " (none)";
  for (const auto& d : reg.searched_dirs()) o << "\n  " << d.string();
  o << "\n";
  return kOk;
}

int cmd_describe(const Registry& reg, const DescribeOptions& opt) {
  const NodeType* t = reg.find(opt.type);
  if (!t) throw CliError(kUsage, "unknown node type '" + opt.type + "' (" + reg.describe_sources() + ")");
  if (opt.json) {
    std::cout << type_json(*t).dump(2) << "\n";
    return kOk;
  }
  print_type(std::cout, *t, true);
  return kOk;
}

}  // namespace ibrflow::cli
