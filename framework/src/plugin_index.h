// What each plugin file registered, remembered between processes, so a
// command opens only the plugins it needs (Registry::load_plugins_for).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace ibrflow::detail {

struct IndexedPlugin {
  std::string name;
  std::vector<std::string> types, commands;
};

class PluginIndex {
 public:
  // A missing, unreadable or malformed file is an empty index: the index is
  // only ever a shortcut, never the truth about a plugin.
  explicit PluginIndex(std::filesystem::path file);
  // Null unless the plugin file's stamp (size, mtime, ctime, inode) is the indexed one.
  const IndexedPlugin* find(const std::filesystem::path& plugin) const;
  void record(const std::filesystem::path& plugin, IndexedPlugin p);
  // Writes the file atomically if anything was recorded. Failures are
  // ignored: a read-only home costs only the time the index would save.
  void save() const;

 private:
  struct Entry {
    std::string stamp;
    IndexedPlugin plugin;
  };
  std::filesystem::path file_;
  std::map<std::string, Entry> entries_;  // by the plugin's absolute path
  bool changed_ = false;
};

}  // namespace ibrflow::detail
