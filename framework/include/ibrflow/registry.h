// Node types known to the runtime, and the plugins that brought them.
#pragma once

#include "ibrflow/node.h"

#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace ibrflow {

// NotOpened: by the plugin index it provides nothing the command needs, so
// its file was not opened (its node_types are the index's).
enum class PluginState { Loaded, LoadError, NotOpened };

// What a command needs from the plugins: node type ids and command names.
struct PluginNeeds {
  std::set<std::string> types;
  std::set<std::string> commands;
};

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
  // As load_plugins, but opens only the plugins that provide `needs`, going by
  // `index` (what each plugin file registered, stamped with the file's size,
  // times and inode): opening a plugin that links libtorch costs a cluster job
  // half a second. A plugin the index does not know, or whose file changed, is
  // opened and indexed; the rest are listed NotOpened. If something needed is
  // still missing (a wrong index), every NotOpened plugin is opened, so the
  // index only ever saves time. An empty `index` opens everything.
  void load_plugins_for(const PluginNeeds& needs, const std::vector<std::filesystem::path>& dirs,
                        const std::filesystem::path& index, bool use_env = true);

  // "plugins: a (loaded), b (load error: ...); searched: /x, /y" for messages.
  std::string describe_sources() const;

 private:
  // The *.so files of `dirs` and IBRFLOW_PLUGIN_PATH, each folder once; records them as searched.
  std::vector<std::filesystem::path> plugin_files(const std::vector<std::filesystem::path>& dirs, bool use_env);
  bool provides_all(const PluginNeeds& needs) const;

  std::map<std::string, NodeType> types_;
  std::map<std::string, CommandSpec> commands_;
  std::vector<PluginStatus> plugins_;
  std::vector<std::filesystem::path> searched_;
  std::vector<void*> handles_;  // kept open for the registry's lifetime
};

// Folder of the plugins built with the running binary (next to it, ../lib/ibrflow/plugins).
std::vector<std::filesystem::path> default_plugin_dirs();

// $IBRFLOW_PLUGIN_INDEX ("off": none), else $XDG_CACHE_HOME/ibrflow-plugins.json
// or ~/.cache/ibrflow-plugins.json; empty when there is no home.
std::filesystem::path default_plugin_index();

}  // namespace ibrflow
