// Where the editor keeps things besides the graph: the autosave copy next to
// the graph and the recent-files list in the user's config folder.
#pragma once

#include "ibrflow/editor/document.h"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::editor {

namespace fs = std::filesystem;

// $XDG_CONFIG_HOME/ibrflow (absolute values only, as the XDG spec says), else
// ~/.config/ibrflow. Throws std::runtime_error when neither is set.
fs::path config_dir();

// "<dir>/.<name>.autosave" for a graph file; for an untitled graph
// "<config_dir>/untitled.autosave".
fs::path autosave_path(const fs::path& graph_file);
// Writes the document's current text atomically (never a half-written copy).
void write_autosave(const Document& doc, const fs::path& file);
// The autosave of `graph_file` when it exists and is newer than the graph
// (what a crash left behind), else nullopt.
std::optional<fs::path> recoverable_autosave(const fs::path& graph_file);

// Decides when to write the autosave: once `period` has passed since the last
// write and the document changed since then, so a crash loses at most one
// period of edits.
class AutosaveTimer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit AutosaveTimer(Clock::duration period = std::chrono::minutes(1)) : period_(period) {}
  bool due(Clock::time_point now, std::uint64_t revision, bool dirty) const;
  void written(Clock::time_point now, std::uint64_t revision);
  void reset(Clock::time_point now, std::uint64_t revision) { written(now, revision); }

 private:
  Clock::duration period_;
  Clock::time_point last_{};
  std::uint64_t revision_ = 0;
};

// Most recent first, no duplicates, at most `max` entries; stored as
// {"recent": ["/abs/a.json", ...]}. A missing or corrupt file reads as empty.
class RecentFiles {
 public:
  explicit RecentFiles(fs::path store, std::size_t max = 10);
  void load();
  void save() const;  // atomic; creates the folder
  void add(const fs::path& file);
  void remove(const fs::path& file);
  const std::vector<fs::path>& items() const { return items_; }
  const fs::path& store() const { return store_; }
  const std::string& warning() const { return warning_; }  // why the file was ignored

 private:
  fs::path store_;
  std::size_t max_;
  std::vector<fs::path> items_;
  std::string warning_;
};

}  // namespace ibrflow::editor
