#include "ibrflow/editor/document.h"

#include "ibrflow/fsutil.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

namespace ibrflow::editor {
namespace {

constexpr std::size_t kMaxSteps = 1000;

bool valid_id(const std::string& id) {
  if (id.empty()) return false;
  return std::all_of(id.begin(), id.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; });
}

// "ibr.segment.slic" -> "slic"; ids allow only [A-Za-z0-9_-].
std::string id_base_of_type(const std::string& type) {
  std::string base = type.substr(type.find_last_of('.') == std::string::npos ? 0 : type.find_last_of('.') + 1);
  for (char& c : base)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) c = '_';
  return base.empty() ? std::string("node") : base;
}

bool is_input_ref(const json& v) {
  return v.is_object() && v.size() == 1 && v.contains("input") && v["input"].is_string();
}

json pos_json(Vec2 p) {
  return json::array({static_cast<long long>(std::lround(p.x)), static_cast<long long>(std::lround(p.y))});
}

void set_pos(Graph& g, const std::string& id, Vec2 p) {
  if (!g.ui.is_object()) g.ui = json::object();
  if (!g.ui.contains(id) || !g.ui[id].is_object()) g.ui[id] = json::object();
  g.ui[id]["pos"] = pos_json(p);
}

std::optional<Vec2> get_pos(const Graph& g, const std::string& id) {
  if (!g.ui.is_object() || !g.ui.contains(id)) return std::nullopt;
  const json& u = g.ui[id];
  if (!u.is_object() || !u.contains("pos")) return std::nullopt;
  const json& p = u["pos"];
  if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) return std::nullopt;
  return Vec2{p[0].get<double>(), p[1].get<double>()};
}

// Error diagnostics as comparable lines.
std::set<std::string> errors_of(Graph g, const Registry& reg) {
  std::set<std::string> out;
  for (const auto& d : validate_graph(g, reg).diagnostics)
    if (d.level == Diagnostic::Level::Error) out.insert((d.node.empty() ? "" : "node '" + d.node + "': ") + d.message);
  return out;
}

bool uses_input(const json& params, const std::string& input) {
  for (const auto& [k, v] : params.items())
    if (is_input_ref(v) && v["input"].get<std::string>() == input) return true;
  return false;
}

}  // namespace

Document::Document(const Registry& reg) : reg_(reg) { clear(); }

template <class F>
void Document::edit(const std::string& label, F&& fn, bool merge) {
  DocState before = state_;
  const std::uint64_t before_rev = revision_;
  try {
    fn(state_.graph);
  } catch (...) {
    state_ = std::move(before);
    throw;
  }
  revision_ = next_revision_++;
  const bool absorb =
      merge && last_merge_open_ && cursor_ == steps_.size() && !steps_.empty() && steps_.back().label == label;
  if (absorb) {
    steps_.back().after = state_;
    steps_.back().after_rev = revision_;
  } else {
    steps_.resize(cursor_);
    steps_.push_back({label, std::move(before), state_, before_rev, revision_});
    if (steps_.size() > kMaxSteps) steps_.erase(steps_.begin());
    cursor_ = steps_.size();
  }
  last_merge_open_ = merge;
}

void Document::reset_history(std::uint64_t rev) {
  steps_.clear();
  cursor_ = 0;
  last_merge_open_ = false;
  revision_ = rev;
  saved_revision_ = rev;
  loaded_revision_ = rev;
}

void Document::clear() {
  state_ = DocState{};
  file_.clear();
  base_dir_ = fs::current_path();
  state_.graph.base_dir = base_dir_;
  loaded_text_ = serialize_graph(state_.graph);
  reset_history(next_revision_++);
}

void Document::load_file(const fs::path& file) {
  std::string text;
  try {
    text = read_file(file, kMaxGraphFileBytes);
  } catch (const std::exception& e) {
    throw GraphParseError(e.what());
  }
  load_text(text, file);
}

void Document::load_text(const std::string& text, const fs::path& file) {
  Graph g = parse_graph(text, file.empty() ? std::string("untitled") : file.string());
  state_ = DocState{std::move(g), {}};
  file_ = file;
  base_dir_ = file.empty() ? fs::current_path() : fs::absolute(file).parent_path();
  state_.graph.base_dir = base_dir_;
  loaded_text_ = text;
  reset_history(next_revision_++);
}

std::string Document::serialize() const {
  return revision_ == loaded_revision_ ? loaded_text_ : serialize_graph(state_.graph);
}

void Document::save(const fs::path& file) {
  const std::string text = serialize();
  write_file_atomic(file, text, true);
  file_ = file;
  base_dir_ = fs::absolute(file).parent_path();
  state_.graph.base_dir = base_dir_;
  loaded_text_ = text;
  loaded_revision_ = revision_;
  saved_revision_ = revision_;
}

Validation Document::validate() const {
  Graph g = state_.graph;
  return validate_graph(g, reg_);
}

std::string Document::unique_id(const std::string& base) const {
  if (!state_.graph.find_node(base)) return base;
  for (int i = 2;; ++i) {
    std::string id = base + "_" + std::to_string(i);
    if (!state_.graph.find_node(id)) return id;
  }
}

const NodeType& Document::type_of(const GraphNode& n) const {
  const NodeType* t = reg_.find(n.type);
  if (!t) throw EditError("node '" + n.id + "' has unknown type '" + n.type + "' (" + reg_.describe_sources() + ")");
  return *t;
}

GraphNode& Document::node_or_throw(const std::string& id) {
  GraphNode* n = state_.graph.find_node(id);
  if (!n) throw EditError("no node '" + id + "' in the graph");
  return *n;
}

std::string Document::add_node(const std::string& type, Vec2 pos, const std::string& id_hint) {
  const NodeType* t = reg_.find(type);
  if (!t) throw EditError("unknown node type '" + type + "' (" + reg_.describe_sources() + ")");
  if (!id_hint.empty() && !valid_id(id_hint))
    throw EditError("node id '" + id_hint + "' may hold only letters, digits, '_' and '-'");
  if (!id_hint.empty() && state_.graph.find_node(id_hint)) throw EditError("a node '" + id_hint + "' already exists");
  const std::string id = id_hint.empty() ? unique_id(id_base_of_type(type)) : id_hint;
  edit("add " + id, [&](Graph& g) {
    GraphNode n;
    n.id = id;
    n.type = type;
    n.version = t->version;
    g.nodes.push_back(std::move(n));
    set_pos(g, id, pos);
  });
  state_.selection = {id};
  return id;
}

void Document::remove_nodes(const std::set<std::string>& ids) {
  if (ids.empty()) return;
  for (const auto& id : ids) node_or_throw(id);
  edit(ids.size() == 1 ? "delete " + *ids.begin() : "delete " + std::to_string(ids.size()) + " nodes", [&](Graph& g) {
    std::erase_if(g.nodes, [&](const GraphNode& n) { return ids.count(n.id) != 0; });
    std::erase_if(g.links, [&](const Link& l) { return ids.count(l.from.node) != 0 || ids.count(l.to.node) != 0; });
    std::erase_if(g.exports, [&](const std::string& e) { return ids.count(e) != 0; });
    for (const auto& id : ids)
      if (g.ui.is_object()) g.ui.erase(id);
  });
  for (const auto& id : ids) state_.selection.erase(id);
}

void Document::move_nodes(const std::set<std::string>& ids, Vec2 delta, bool merge) {
  std::map<std::string, Vec2> pos;
  for (const auto& id : ids) {
    node_or_throw(id);
    const Vec2 p = position(id).value_or(Vec2{});
    pos[id] = {p.x + delta.x, p.y + delta.y};
  }
  set_positions(pos, merge);
}

void Document::set_positions(const std::map<std::string, Vec2>& pos, bool merge) {
  if (pos.empty()) return;
  for (const auto& [id, p] : pos) node_or_throw(id);
  edit(
      "move",
      [&](Graph& g) {
        for (const auto& [id, p] : pos) set_pos(g, id, p);
      },
      merge);
}

std::optional<Vec2> Document::position(const std::string& id) const { return get_pos(state_.graph, id); }

LinkCheck Document::check_link(const Link& l) const {
  LinkCheck c;
  const Graph& g = state_.graph;
  const GraphNode* a = g.find_node(l.from.node);
  const GraphNode* b = g.find_node(l.to.node);
  if (!a || !b) {
    c.reason = "no node '" + (a ? l.to.node : l.from.node) + "' in the graph";
    return c;
  }
  if (std::find(g.links.begin(), g.links.end(), l) != g.links.end()) {
    c.reason = "'" + to_string(l) + "' is already linked";
    return c;
  }
  Graph trial = g;
  if (const NodeType* tb = reg_.find(b->type))
    if (const PortSpec* in = tb->find_input(l.to.port); in && !in->multi)
      for (const auto& old : g.links)
        if (old.to == l.to) c.replaces = old;
  if (c.replaces) std::erase(trial.links, *c.replaces);
  const std::set<std::string> before = errors_of(trial, reg_);
  trial.links.push_back(l);
  std::string reason;
  for (const auto& e : errors_of(trial, reg_))
    if (!before.count(e)) reason += (reason.empty() ? "" : "; ") + e;
  c.ok = reason.empty();
  c.reason = reason;
  if (!c.ok) c.replaces.reset();
  return c;
}

void Document::connect(const Link& l) {
  const LinkCheck c = check_link(l);
  if (!c.ok) throw EditError("cannot link " + to_string(l) + ": " + c.reason);
  edit("link " + to_string(l), [&](Graph& g) {
    if (c.replaces) {
      // Keep the input's place in link order: multi inputs read in that order.
      auto it = std::find(g.links.begin(), g.links.end(), *c.replaces);
      *it = l;
    } else {
      g.links.push_back(l);
    }
  });
}

void Document::disconnect(const Link& l) {
  if (std::find(state_.graph.links.begin(), state_.graph.links.end(), l) == state_.graph.links.end())
    throw EditError("no link '" + to_string(l) + "' in the graph");
  edit("unlink " + to_string(l), [&](Graph& g) { std::erase(g.links, l); });
}

void Document::set_param(const std::string& node, const std::string& param, const json& value, bool merge) {
  GraphNode& n = node_or_throw(node);
  const NodeType& t = type_of(n);
  const ParamSpec* s = t.find_param(param);
  if (!s) throw EditError("node '" + node + "' (" + n.type + ") has no param '" + param + "'");
  if (is_input_ref(value)) {
    if (!state_.graph.find_input(value["input"].get<std::string>()))
      throw EditError("node '" + node + "': param '" + param + "' refers to unknown graph input '" +
                      value["input"].get<std::string>() + "'");
  } else if (auto e = check_param(*s, value)) {
    throw EditError("node '" + node + "': " + *e);
  }
  edit(
      "set " + node + "." + param, [&](Graph& g) { g.find_node(node)->params[param] = value; }, merge);
}

void Document::reset_param(const std::string& node, const std::string& param) {
  GraphNode& n = node_or_throw(node);
  if (!n.params.contains(param)) return;  // already the default: nothing to undo
  edit("reset " + node + "." + param, [&](Graph& g) { g.find_node(node)->params.erase(param); });
}

void Document::bind_param(const std::string& node, const std::string& param, const std::string& input) {
  set_param(node, param, json{{"input", input}});
}

void Document::add_input(const GraphInput& in) {
  if (!valid_id(in.name))
    throw EditError("graph input name '" + in.name + "' may hold only letters, digits, '_' and '-'");
  if (state_.graph.find_input(in.name)) throw EditError("graph input '" + in.name + "' already exists");
  edit("add input " + in.name, [&](Graph& g) { g.inputs.push_back(in); });
}

void Document::set_input_value(const std::string& name, const json& value, bool merge) {
  if (!state_.graph.find_input(name)) throw EditError("no graph input '" + name + "'");
  edit(
      "set input " + name,
      [&](Graph& g) {
        for (auto& in : g.inputs)
          if (in.name == name) in.default_value = value;
      },
      merge);
}

void Document::remove_input(const std::string& name) {
  if (!state_.graph.find_input(name)) throw EditError("no graph input '" + name + "'");
  for (const auto& n : state_.graph.nodes)
    if (uses_input(n.params, name)) throw EditError("graph input '" + name + "' is used by node '" + n.id + "'");
  edit("remove input " + name,
       [&](Graph& g) { std::erase_if(g.inputs, [&](const GraphInput& i) { return i.name == name; }); });
}

void Document::set_header(const std::string& id, const std::string& doc) {
  if (id == state_.graph.id && doc == state_.graph.doc) return;
  edit("graph header", [&](Graph& g) {
    g.id = id;
    g.doc = doc;
  });
}

void Document::set_exported(const std::string& node, bool on) {
  node_or_throw(node);
  if (exported(node) == on) return;  // nothing to undo
  edit((on ? "export " : "unexport ") + node, [&](Graph& g) {
    if (on)
      g.exports.push_back(node);
    else
      std::erase(g.exports, node);
  });
}

bool Document::exported(const std::string& node) const {
  const auto& e = state_.graph.exports;
  return std::find(e.begin(), e.end(), node) != e.end();
}

std::string Document::copy(const std::set<std::string>& ids) const {
  Graph sub;
  for (const auto& n : state_.graph.nodes)
    if (ids.count(n.id)) sub.nodes.push_back(n);
  for (const auto& l : state_.graph.links)
    if (ids.count(l.from.node) && ids.count(l.to.node)) sub.links.push_back(l);
  for (const auto& n : sub.nodes)
    if (state_.graph.ui.is_object() && state_.graph.ui.contains(n.id)) sub.ui[n.id] = state_.graph.ui[n.id];
  return serialize_graph(sub);
}

std::vector<std::string> Document::paste(const std::string& clip, Vec2 offset) {
  Graph src;
  try {
    src = parse_graph(clip, "clipboard");
  } catch (const GraphParseError& e) {
    throw EditError(std::string("the clipboard holds no ibrflow nodes: ") + e.what());
  }
  if (src.nodes.empty()) return {};
  std::map<std::string, std::string> rename;
  std::set<std::string> taken;
  for (const auto& n : state_.graph.nodes) taken.insert(n.id);
  for (const auto& n : src.nodes) {
    std::string id = n.id;
    for (int i = 2; taken.count(id); ++i) id = n.id + "_" + std::to_string(i);
    taken.insert(id);
    rename[n.id] = id;
  }
  std::vector<std::string> added;
  edit("paste " + std::to_string(src.nodes.size()) + " nodes", [&](Graph& g) {
    for (auto n : src.nodes) {
      const Vec2 p = get_pos(src, n.id).value_or(Vec2{});
      const json u =
          src.ui.is_object() && src.ui.contains(n.id) && src.ui[n.id].is_object() ? src.ui[n.id] : json::object();
      n.id = rename.at(n.id);
      g.ui[n.id] = u;
      set_pos(g, n.id, {p.x + offset.x, p.y + offset.y});
      added.push_back(n.id);
      g.nodes.push_back(std::move(n));
    }
    for (auto l : src.links) {
      l.from.node = rename.at(l.from.node);
      l.to.node = rename.at(l.to.node);
      g.links.push_back(l);
    }
  });
  state_.selection = {added.begin(), added.end()};
  return added;
}

std::vector<std::string> Document::duplicate(const std::set<std::string>& ids, Vec2 offset) {
  return paste(copy(ids), offset);
}

void Document::select(const std::set<std::string>& ids, bool additive) {
  if (!additive) state_.selection.clear();
  for (const auto& id : ids)
    if (state_.graph.find_node(id)) state_.selection.insert(id);
}

std::string Document::undo_label() const { return can_undo() ? steps_[cursor_ - 1].label : ""; }
std::string Document::redo_label() const { return can_redo() ? steps_[cursor_].label : ""; }

bool Document::undo() {
  if (!can_undo()) return false;
  const Step& s = steps_[--cursor_];
  state_ = s.before;
  state_.graph.base_dir = base_dir_;
  revision_ = s.before_rev;
  last_merge_open_ = false;
  return true;
}

bool Document::redo() {
  if (!can_redo()) return false;
  const Step& s = steps_[cursor_++];
  state_ = s.after;
  state_.graph.base_dir = base_dir_;
  revision_ = s.after_rev;
  last_merge_open_ = false;
  return true;
}

}  // namespace ibrflow::editor
