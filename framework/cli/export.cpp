#include "export.h"

#include "cli.h"
#include "ibrflow/cache.h"
#include "ibrflow/fsutil.h"

#include <spdlog/spdlog.h>

#include <fcntl.h>

#include <algorithm>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace ibrflow::cli {
namespace {

// Temp folders are ".<unique_name(kTempName)>" = ".export-<pid>-<n>-<random>".
constexpr const char* kTempName = "export";

[[noreturn]] void fail(const fs::path& what, const std::string& why) {
  throw CliError(kUsage, "cannot export to '" + what.string() + "': " + why);
}

// Temp folders of exports that were killed half-way; the pid in the name is their owner.
void remove_abandoned(const fs::path& out) {
  std::error_code ec;
  const std::string prefix = "." + std::string(kTempName) + "-";
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (!process_alive(pid)) fs::remove_all(e.path(), ec);
  }
}

// Puts `fresh` at `dst`; an existing `dst` ends up at `fresh` for removal.
void swap_into_place(const fs::path& fresh, const fs::path& dst) {
  if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, dst.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno == EEXIST &&
      ::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, dst.c_str(), RENAME_EXCHANGE) == 0)
    return;
  if (errno != EINVAL && errno != ENOSYS) fail(dst, std::strerror(errno));
  // Filesystems without renameat2 flags: the old folder disappears for an
  // instant, but the new one still only appears complete.
  const fs::path old = fresh.parent_path() / ("." + unique_name(kTempName));
  std::error_code ec;
  fs::rename(dst, old, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) fail(dst, ec.message());
  fs::rename(fresh, dst, ec);
  if (ec) fail(dst, ec.message());
  fs::rename(old, fresh, ec);
}

}  // namespace

std::vector<Exported> export_outputs(const fs::path& out, const std::vector<const NodeStats*>& nodes) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) fail(out, ec.message());
  remove_abandoned(out);
  std::vector<Exported> done;
  for (const NodeStats* s : nodes) {
    for (const auto& [port, src] : s->outputs) {
      const fs::path dst = out / s->node / port;
      const fs::path tmp = out / ("." + unique_name(kTempName));
      try {
        fs::copy(src, tmp, fs::copy_options::recursive);
        fs::create_directories(dst.parent_path());
      } catch (const fs::filesystem_error& e) {
        fs::remove_all(tmp, ec);
        fail(dst, e.code().message());
      }
      swap_into_place(tmp, dst);
      fs::remove_all(tmp, ec);
      done.push_back({s->node, port, dst});
    }
  }
  return done;
}

std::vector<std::string> export_targets(const Graph& g, const std::vector<std::string>& to) {
  if (!to.empty()) return to;
  std::vector<std::string> out;
  for (const auto& n : g.nodes) {
    bool feeds = false;
    for (const auto& l : g.links) feeds = feeds || l.from.node == n.id;
    const bool listed = std::find(g.exports.begin(), g.exports.end(), n.id) != g.exports.end();
    if (!feeds || listed) out.push_back(n.id);
  }
  return out;
}

json export_run(const fs::path& out, const Graph& g, const std::vector<std::string>& to,
                const RunResult& res, std::vector<Exported>& exported) {
  std::vector<const NodeStats*> finished;
  for (const auto& id : export_targets(g, to))
    if (const NodeStats* s = res.find(id);
        s && (s->state == NodeState::Done || s->state == NodeState::Cached))
      finished.push_back(s);
  exported = export_outputs(out, finished);

  json report = res.to_json(g);
  json ex = json::object();
  for (const auto& e : exported) {
    ex[e.node][e.port] = e.dir.string();
    spdlog::debug("exported {}.{} to {}", e.node, e.port, e.dir.string());
  }
  report["out"] = out.string();
  report["exported"] = ex;
  return report;
}

}  // namespace ibrflow::cli
