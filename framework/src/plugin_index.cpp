#include "plugin_index.h"

#include "ibrflow/fsutil.h"

#include <nlohmann/json.hpp>
#include <sys/stat.h>

namespace ibrflow::detail {
namespace {

constexpr int kIndexSchema = 1;
constexpr std::uintmax_t kMaxIndexBytes = 16u << 20;

// What changes when a plugin is rebuilt, replaced or copied over, read
// without opening it.
std::string stamp_of(const std::filesystem::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return {};
  return std::to_string(st.st_size) + ":" + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec) + ":" + std::to_string(st.st_ctim.tv_sec) + "." +
         std::to_string(st.st_ctim.tv_nsec) + ":" + std::to_string(st.st_ino);
}

std::string key_of(const std::filesystem::path& p) {
  std::error_code ec;
  const auto abs = std::filesystem::absolute(p, ec);
  return (ec ? p : abs).lexically_normal().string();
}

std::vector<std::string> strings(const nlohmann::json& a) {
  std::vector<std::string> v;
  for (const auto& s : a) v.push_back(s.get<std::string>());
  return v;
}

}  // namespace

PluginIndex::PluginIndex(std::filesystem::path file) : file_(std::move(file)) {
  if (file_.empty() || !regular_file_problem(file_, kMaxIndexBytes).empty()) return;
  try {
    const auto j = nlohmann::json::parse(read_file(file_, kMaxIndexBytes));
    if (j.at("ibrflow_plugin_index").get<int>() != kIndexSchema) return;
    for (const auto& [path, e] : j.at("plugins").items())
      entries_[path] = {e.at("stamp").get<std::string>(),
                        {e.at("name").get<std::string>(), strings(e.at("types")), strings(e.at("commands"))}};
  } catch (const std::exception&) {
    entries_.clear();  // rewritten whole at the next save
    changed_ = true;
  }
}

const IndexedPlugin* PluginIndex::find(const std::filesystem::path& plugin) const {
  const auto it = entries_.find(key_of(plugin));
  if (it == entries_.end()) return nullptr;
  const std::string now = stamp_of(plugin);
  return !now.empty() && now == it->second.stamp ? &it->second.plugin : nullptr;
}

void PluginIndex::record(const std::filesystem::path& plugin, IndexedPlugin p) {
  const std::string stamp = stamp_of(plugin);
  if (stamp.empty()) return;
  entries_[key_of(plugin)] = {stamp, std::move(p)};
  changed_ = true;
}

void PluginIndex::save() const {
  if (!changed_ || file_.empty()) return;
  nlohmann::json plugins = nlohmann::json::object();
  for (const auto& [path, e] : entries_)
    if (!stamp_of(path).empty())  // a plugin deleted since is forgotten
      plugins[path] = {
          {"stamp", e.stamp}, {"name", e.plugin.name}, {"types", e.plugin.types}, {"commands", e.plugin.commands}};
  const nlohmann::json j = {{"ibrflow_plugin_index", kIndexSchema}, {"plugins", plugins}};
  try {
    std::error_code ec;
    std::filesystem::create_directories(file_.parent_path(), ec);
    write_file_atomic(file_, j.dump(1) + "\n", /*sync=*/false);
  } catch (const std::exception&) {
  }
}

}  // namespace ibrflow::detail
