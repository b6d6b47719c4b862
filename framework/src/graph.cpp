#include "ibrflow/graph.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/json_io.h"

#include <cctype>

namespace ibrflow {
namespace {

[[noreturn]] void fail(const std::string& src, const std::string& what) { throw GraphParseError(src + ": " + what); }

bool valid_node_id(const std::string& id) {
  if (id.empty()) return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

std::optional<ParamKind> kind_from_string(const std::string& s) {
  for (auto k : {ParamKind::Int, ParamKind::Float, ParamKind::Bool, ParamKind::Enum, ParamKind::String, ParamKind::Path,
                 ParamKind::Vec2, ParamKind::Vec3})
    if (to_string(k) == s) return k;
  return std::nullopt;
}

void expect(bool ok, const std::string& src, const std::string& what) {
  if (!ok) fail(src, what);
}

std::vector<GraphSweep> parse_sweeps(const json& j, const std::string& src) {
  expect(j.is_object(), src, "'sweeps' must be an object {\"<name>\": {\"param\": \"node.param\", \"values\": [...]}}");
  std::vector<GraphSweep> out;
  for (const auto& [name, v] : j.items()) {
    const std::string where = "sweep '" + printable(name) + "'";
    expect(valid_node_id(name), src, where + ": names may hold only letters, digits, '_' and '-'");
    expect(v.is_object(), src, where + " must be an object with 'param' and 'values'");
    for (const auto& [k, x] : v.items())
      expect(k == "param" || k == "values", src, where + ": unknown field '" + printable(k) + "'");
    expect(v.contains("param") && v["param"].is_string() && !v["param"].get<std::string>().empty(), src,
           where + ": 'param' must be \"node.param\" or a graph input name");
    expect(v.contains("values") && v["values"].is_array(), src, where + ": 'values' must be an array");
    GraphSweep s;
    s.name = name;
    s.param = v["param"].get<std::string>();
    s.values.assign(v["values"].begin(), v["values"].end());
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

GraphNode* Graph::find_node(const std::string& id) {
  for (auto& n : nodes)
    if (n.id == id) return &n;
  return nullptr;
}
const GraphNode* Graph::find_node(const std::string& id) const { return const_cast<Graph*>(this)->find_node(id); }
const GraphInput* Graph::find_input(const std::string& name) const {
  for (const auto& i : inputs)
    if (i.name == name) return &i;
  return nullptr;
}

std::string to_string(const Link& l) { return l.from.node + "." + l.from.port + " -> " + l.to.node + "." + l.to.port; }

std::optional<Link> parse_link(const std::string& s) {
  const auto arrow = s.find("->");
  if (arrow == std::string::npos) return std::nullopt;
  auto trim = [](std::string x) {
    const auto b = x.find_first_not_of(" \t");
    const auto e = x.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : x.substr(b, e - b + 1);
  };
  auto endpoint = [&](const std::string& x) -> std::optional<Endpoint> {
    const std::string t = trim(x);
    const auto dot = t.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == t.size()) return std::nullopt;
    Endpoint e{t.substr(0, dot), t.substr(dot + 1)};
    if (!valid_node_id(e.node) || e.port.find_first_of(" .\t") != std::string::npos) return std::nullopt;
    return e;
  };
  auto a = endpoint(s.substr(0, arrow));
  auto b = endpoint(s.substr(arrow + 2));
  if (!a || !b) return std::nullopt;
  return Link{*a, *b};
}

Graph parse_graph(const std::string& text, const std::string& src) {
  json j;
  try {
    j = parse_json(text, src);
  } catch (const JsonError& e) {
    throw GraphParseError(e.what());
  }
  expect(j.is_object(), src, "a graph file must hold a JSON object");
  for (const auto& [k, v] : j.items())
    expect(k == "ibrflow_graph" || k == "id" || k == "doc" || k == "inputs" || k == "nodes" || k == "links" ||
               k == "exports" || k == "sweeps" || k == "ui",
           src, "unknown top-level field '" + printable(k) + "'");
  expect(j.contains("ibrflow_graph") && j["ibrflow_graph"].is_number_integer(), src,
         "missing or non-integer 'ibrflow_graph' schema version");
  // Compared as the JSON number it is: get<int>() would wrap 4294967297 to 1.
  const json& sv = j["ibrflow_graph"];
  const bool newer = sv.is_number_unsigned() ? sv.get<std::uint64_t>() > std::uint64_t(kGraphSchema)
                                             : sv.get<long long>() > kGraphSchema;
  expect(!newer, src,
         "graph schema " + sv.dump() + " is newer than this ibrflow reads (" + std::to_string(kGraphSchema) + ")");
  expect(sv.get<long long>() >= 1, src, "invalid graph schema version " + sv.dump());

  Graph g;
  auto str = [&](const json& o, const char* k, const std::string& where) {
    if (!o.contains(k)) return std::string();
    expect(o[k].is_string(), src, where + ": '" + printable(k) + "' must be a string");
    return o[k].get<std::string>();
  };
  g.id = str(j, "id", "graph");
  g.doc = str(j, "doc", "graph");

  if (j.contains("inputs")) {
    expect(j["inputs"].is_object(), src, "'inputs' must be an object");
    for (const auto& [name, v] : j["inputs"].items()) {
      const std::string where = "graph input '" + printable(name) + "'";
      expect(valid_node_id(name), src, where + ": invalid name");
      expect(v.is_object(), src, where + " must be an object");
      for (const auto& [k, x] : v.items())
        expect(k == "kind" || k == "default" || k == "doc", src, where + ": unknown field '" + printable(k) + "'");
      GraphInput in;
      in.name = name;
      const std::string kind = str(v, "kind", where);
      auto pk = kind_from_string(kind.empty() ? "string" : kind);
      expect(pk.has_value(), src, where + ": unknown kind '" + printable(kind) + "'");
      in.kind = *pk;
      in.default_value = v.value("default", json());
      in.doc = str(v, "doc", where);
      g.inputs.push_back(std::move(in));
    }
  }

  expect(j.contains("nodes") && j["nodes"].is_object(), src, "missing 'nodes' object");
  for (const auto& [id, v] : j["nodes"].items()) {
    const std::string where = "node '" + printable(id) + "'";
    expect(valid_node_id(id), src, where + ": ids may hold only letters, digits, '_' and '-'");
    expect(v.is_object(), src, where + " must be an object");
    for (const auto& [k, x] : v.items())
      expect(k == "type" || k == "version" || k == "params", src, where + ": unknown field '" + printable(k) + "'");
    GraphNode n;
    n.id = id;
    n.type = str(v, "type", where);
    expect(!n.type.empty(), src, where + ": missing 'type'");
    if (v.contains("version")) {
      expect(v["version"].is_number_integer() && v["version"].get<long long>() >= 1 &&
                 v["version"].get<long long>() < (1 << 30),
             src, where + ": 'version' must be a positive integer");
      n.version = v["version"].get<int>();
    }
    if (v.contains("params")) {
      expect(v["params"].is_object(), src, where + ": 'params' must be an object");
      n.params = v["params"];
    }
    g.nodes.push_back(std::move(n));
  }

  if (j.contains("links")) {
    expect(j["links"].is_array(), src, "'links' must be an array of \"a.out -> b.in\" strings");
    for (const auto& v : j["links"]) {
      expect(v.is_string(), src, "link " + v.dump() + " must be a string \"a.out -> b.in\"");
      auto l = parse_link(v.get<std::string>());
      expect(l.has_value(), src,
             "malformed link \"" + printable(v.get<std::string>()) + "\" (expected \"node.output -> node.input\")");
      g.links.push_back(*l);
    }
  }
  if (j.contains("exports")) {
    expect(j["exports"].is_array(), src, "'exports' must be an array of node ids");
    for (const auto& v : j["exports"]) {
      expect(v.is_string(), src, "export " + v.dump() + " must be a node id string");
      g.exports.push_back(v.get<std::string>());
    }
  }
  if (j.contains("sweeps")) g.sweeps = parse_sweeps(j["sweeps"], src);
  if (j.contains("ui")) {
    expect(j["ui"].is_object(), src, "'ui' must be an object");
    g.ui = j["ui"];
  }
  return g;
}

Graph load_graph_file(const std::filesystem::path& file) {
  std::string text;
  try {
    text = read_file(file, kMaxGraphFileBytes);
  } catch (const std::exception& e) {
    throw GraphParseError(e.what());
  }
  Graph g = parse_graph(text, file.string());
  g.base_dir = std::filesystem::absolute(file).parent_path();
  return g;
}

json graph_to_json(const Graph& g) {
  json j = json::object();
  j["ibrflow_graph"] = kGraphSchema;
  if (!g.id.empty()) j["id"] = g.id;
  if (!g.doc.empty()) j["doc"] = g.doc;
  if (!g.inputs.empty()) {
    json ins = json::object();
    for (const auto& i : g.inputs) {
      json o = json::object();
      o["kind"] = std::string(to_string(i.kind));
      if (!i.default_value.is_null()) o["default"] = i.default_value;
      if (!i.doc.empty()) o["doc"] = i.doc;
      ins[i.name] = o;
    }
    j["inputs"] = ins;
  }
  json nodes = json::object();
  for (const auto& n : g.nodes) {
    json o = json::object();
    o["type"] = n.type;
    o["version"] = n.version;
    if (!n.params.empty()) o["params"] = n.params;
    nodes[n.id] = o;
  }
  j["nodes"] = nodes;
  json links = json::array();
  for (const auto& l : g.links) links.push_back(to_string(l));
  j["links"] = links;
  if (!g.exports.empty()) j["exports"] = g.exports;
  if (!g.sweeps.empty()) {
    json sw = json::object();
    for (const auto& s : g.sweeps) {
      json o = json::object();
      o["param"] = s.param;
      o["values"] = s.values;
      sw[s.name] = o;
    }
    j["sweeps"] = sw;
  }
  if (!g.ui.empty()) j["ui"] = g.ui;
  return j;
}

std::string serialize_graph(const Graph& g) { return graph_to_json(g).dump(2) + "\n"; }

void save_graph_file(const Graph& g, const std::filesystem::path& file) {
  write_file_atomic(file, serialize_graph(g), true);
}

}  // namespace ibrflow
