// The editor's model of one graph file: the graph the CLI runs, node positions
// (in the graph's own `ui` block), the selection and an undo history.
//
// Every edit is one undoable step; a failed edit throws EditError and leaves
// the document unchanged. Link checks ask the runtime's validate_graph, so the
// editor refuses exactly the links a run would refuse, with its reason.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow/validate.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ibrflow::editor {

namespace fs = std::filesystem;

// An edit that cannot be made; the message says why (names node/port/param).
struct EditError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct Vec2 {
  double x = 0, y = 0;
  bool operator==(const Vec2&) const = default;
};

struct LinkCheck {
  bool ok = false;
  std::string reason;            // why it is refused (empty when ok)
  std::optional<Link> replaces;  // the link a single input already had
};

// What undo/redo restore.
struct DocState {
  Graph graph;
  std::set<std::string> selection;
};

class Document {
 public:
  explicit Document(const Registry& reg);

  // Files. load_* replace the document (history cleared); they throw
  // GraphParseError for a file that is not a graph.
  void load_file(const fs::path& file);
  // `file` is where saving goes (empty: untitled).
  void load_text(const std::string& text, const fs::path& file);
  void clear();  // an empty, untitled graph
  // Writes atomically; the document becomes clean and its file `file`.
  void save(const fs::path& file);
  // The text save() writes: the loaded bytes while the graph is unchanged,
  // else ibrflow's serializer (so a graph saved by ibrflow round-trips byte
  // for byte apart from what was edited).
  std::string serialize() const;
  const fs::path& file() const { return file_; }
  bool dirty() const { return revision_ != saved_revision_; }
  // For a recovered autosave: the graph file on disk differs from this.
  void mark_unsaved() { saved_revision_ = 0; }  // 0 is never a revision
  // Changes on every edit, undo and redo (not on selection changes).
  std::uint64_t revision() const { return revision_; }

  const Graph& graph() const { return state_.graph; }
  const Registry& registry() const { return reg_; }
  // The runtime's verdict on the current graph (validated on a copy).
  Validation validate() const;

  // Nodes. add_node returns the id given (id_hint, else from the type).
  std::string add_node(const std::string& type, Vec2 pos, const std::string& id_hint = "");
  void remove_nodes(const std::set<std::string>& ids);
  // A drag calls this every frame with merge = true: one undo step per drag.
  void move_nodes(const std::set<std::string>& ids, Vec2 delta, bool merge = false);
  // Absolute positions (for nodes the canvas laid out itself); same merging.
  void set_positions(const std::map<std::string, Vec2>& pos, bool merge = false);
  // Position the user gave the node, if any (from the graph's ui block).
  std::optional<Vec2> position(const std::string& id) const;

  // Links.
  LinkCheck check_link(const Link& l) const;
  void connect(const Link& l);  // replaces a single input's link; throws with the reason
  void disconnect(const Link& l);

  // Params: `value` is checked against the spec (graph input refs
  // {"input": "name"} are accepted when the input exists).
  void set_param(const std::string& node, const std::string& param, const json& value, bool merge = false);
  void reset_param(const std::string& node, const std::string& param);
  void bind_param(const std::string& node, const std::string& param, const std::string& input);

  // Graph inputs and header.
  void add_input(const GraphInput& in);
  void set_input_value(const std::string& name, const json& value, bool merge = false);
  void remove_input(const std::string& name);  // refused while a param uses it
  void set_header(const std::string& id, const std::string& doc);
  // The graph's "exports": nodes whose outputs `ibrflow run` exports besides
  // the sinks. Turning one on appends it (file order is kept); deleting a
  // node drops it from the list.
  void set_exported(const std::string& node, bool exported);
  bool exported(const std::string& node) const;

  // Clipboard: JSON text of the nodes, the links among them and their ui.
  std::string copy(const std::set<std::string>& ids) const;
  // Adds the clipboard's nodes under fresh ids, moved by `offset`; selects and returns them.
  std::vector<std::string> paste(const std::string& clip, Vec2 offset);
  std::vector<std::string> duplicate(const std::set<std::string>& ids, Vec2 offset = {40, 40});

  // Selection (not an edit; undo restores the selection of its step).
  const std::set<std::string>& selection() const { return state_.selection; }
  void select(const std::set<std::string>& ids, bool additive = false);

  bool can_undo() const { return cursor_ > 0; }
  bool can_redo() const { return cursor_ < steps_.size(); }
  std::string undo_label() const;
  std::string redo_label() const;
  bool undo();
  bool redo();
  // Ends a run of merged edits (a drag released, a slider let go).
  void close_merge() { last_merge_open_ = false; }

  // A fresh node id: `base`, else base_2, base_3, ...
  std::string unique_id(const std::string& base) const;

 private:
  struct Step {
    std::string label;
    DocState before, after;
    std::uint64_t before_rev = 0, after_rev = 0;
  };
  template <class F>
  void edit(const std::string& label, F&& fn, bool merge = false);
  const NodeType& type_of(const GraphNode& n) const;
  GraphNode& node_or_throw(const std::string& id);
  void reset_history(std::uint64_t rev);

  const Registry& reg_;
  DocState state_;
  fs::path base_dir_;  // relative paths resolve here; not part of undo
  fs::path file_;
  std::string loaded_text_;  // bytes of the file as loaded or last saved
  std::uint64_t loaded_revision_ = 0;
  std::uint64_t revision_ = 0, saved_revision_ = 0, next_revision_ = 1;
  std::vector<Step> steps_;
  std::size_t cursor_ = 0;
  bool last_merge_open_ = false;  // the top step may absorb a merge edit
};

}  // namespace ibrflow::editor
