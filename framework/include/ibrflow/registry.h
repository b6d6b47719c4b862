// Node types known to the runtime, and the plugins that brought them.
#pragma once

#include "ibrflow/node.h"

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ibrflow {

enum class PluginState { Loaded, LoadError };

// A CLI subcommand contributed by a plugin (`ibrflow scene info ...`), so
// domain tools live with their nodes and the CLI stays domain-free.
struct CommandSpec {
  std::string name;   // first word after `ibrflow`
  std::string usage;  // "info PATH [--json] | topview PATH OUT.png"
  std::string doc;    // one line
  // Gets the words after the name; returns the process exit code. Errors
  // are printed by the command itself.
  std::function<int(const std::vector<std::string>& args)> run;
  std::string plugin;  // filled in by the registry
};

struct PluginStatus {
  std::string name;  // from the plugin, or the file stem when it did not load
  std::filesystem::path file;
  PluginState state = PluginState::Loaded;
  std::string error;  // why it did not load
  std::vector<std::string> node_types;
};

class Registry {
 public:
  // Adds a node type; throws std::runtime_error on a duplicate id, naming
  // both plugins, or on a malformed descriptor (empty id, duplicate port...).
  void add(NodeType t, const std::string& plugin = "builtin");
  const NodeType* find(const std::string& id) const;
  std::vector<const NodeType*> types() const;  // sorted by id

  // Throws on a duplicate name, naming both plugins.
  void add_command(CommandSpec c, const std::string& plugin = "builtin");
  const CommandSpec* find_command(const std::string& name) const;
  std::vector<const CommandSpec*> commands() const;  // sorted by name

  const std::vector<PluginStatus>& plugins() const { return plugins_; }
  const std::vector<std::filesystem::path>& searched_dirs() const { return searched_; }

  // Loads one plugin file; its status is recorded whatever happens.
  const PluginStatus& load_plugin(const std::filesystem::path& file);
  // Loads every plugin in `dirs` (in order), then those in IBRFLOW_PLUGIN_PATH
  // (':'-separated folders).
  void load_plugins(const std::vector<std::filesystem::path>& dirs, bool use_env = true);

  // "plugins: a (loaded), b (load error: ...); searched: /x, /y" for messages.
  std::string describe_sources() const;

 private:
  std::map<std::string, NodeType> types_;
  std::map<std::string, CommandSpec> commands_;
  std::vector<PluginStatus> plugins_;
  std::vector<std::filesystem::path> searched_;
  std::vector<void*> handles_;  // kept open for the registry's lifetime
};

// Folder of the plugins built with the running binary (next to it, ../lib/ibrflow/plugins).
std::vector<std::filesystem::path> default_plugin_dirs();

}  // namespace ibrflow
