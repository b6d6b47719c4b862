#include "ibrflow/editor/files.h"

#include "ibrflow/fsutil.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace ibrflow::editor {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

fs::path normal(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p).lexically_normal() : a;
}

}  // namespace

fs::path config_dir() {
  if (auto x = env("XDG_CONFIG_HOME"); !x.empty() && fs::path(x).is_absolute()) return fs::path(x) / "ibrflow";
  if (auto h = env("HOME"); !h.empty()) return fs::path(h) / ".config" / "ibrflow";
  throw std::runtime_error("no config folder: neither XDG_CONFIG_HOME nor HOME is set");
}

fs::path autosave_path(const fs::path& graph_file) {
  if (graph_file.empty()) return config_dir() / "untitled.autosave";
  const fs::path abs = fs::absolute(graph_file);
  return abs.parent_path() / ("." + abs.filename().string() + ".autosave");
}

void write_autosave(const Document& doc, const fs::path& file) {
  fs::create_directories(file.parent_path());
  // No fsync: this runs on the UI thread every minute and a lost autosave
  // after a power cut costs at most one more minute.
  write_file_atomic(file, doc.serialize(), false);
}

std::optional<fs::path> recoverable_autosave(const fs::path& graph_file) {
  const fs::path a = autosave_path(graph_file);
  std::error_code ec;
  if (!fs::exists(a, ec)) return std::nullopt;
  if (graph_file.empty() || !fs::exists(graph_file, ec)) return a;
  const auto ta = fs::last_write_time(a, ec);
  if (ec) return std::nullopt;
  const auto tg = fs::last_write_time(graph_file, ec);
  if (ec || ta > tg) return a;
  return std::nullopt;
}

bool AutosaveTimer::due(Clock::time_point now, std::uint64_t revision, bool dirty) const {
  return dirty && revision != revision_ && now - last_ >= period_;
}

void AutosaveTimer::written(Clock::time_point now, std::uint64_t revision) {
  last_ = now;
  revision_ = revision;
}

RecentFiles::RecentFiles(fs::path store, std::size_t max) : store_(std::move(store)), max_(max) {}

void RecentFiles::load() {
  items_.clear();
  warning_.clear();
  std::error_code ec;
  if (!fs::exists(store_, ec)) return;
  try {
    const json j = json::parse(read_file(store_));
    if (!j.is_object() || !j.contains("recent") || !j["recent"].is_array())
      throw std::runtime_error("expected {\"recent\": [paths]}");
    for (const auto& v : j["recent"])
      if (v.is_string() && items_.size() < max_) items_.emplace_back(v.get<std::string>());
  } catch (const std::exception& e) {
    items_.clear();
    warning_ = store_.string() + ": ignored (" + e.what() + ")";
  }
}

void RecentFiles::save() const {
  json list = json::array();
  for (const auto& p : items_) list.push_back(p.string());
  fs::create_directories(store_.parent_path());
  write_file_atomic(store_, json{{"recent", list}}.dump(2) + "\n", false);
}

void RecentFiles::add(const fs::path& file) {
  const fs::path p = normal(file);
  std::erase(items_, p);
  items_.insert(items_.begin(), p);
  if (items_.size() > max_) items_.resize(max_);
}

void RecentFiles::remove(const fs::path& file) { std::erase(items_, normal(file)); }

}  // namespace ibrflow::editor
