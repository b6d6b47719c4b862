#include "export.h"

#include "cli.h"
#include "ibrflow/cache.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/json_io.h"

#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace ibrflow::cli {
namespace {

// Temp folders are ".<unique_name(kTempName)>" = ".export-<pid>-<n>-<random>",
// holding owner.json (who made it) and data/ (what is renamed into place).
// The name alone proves nothing: a user's own ".export-notes" must survive.
constexpr const char* kTempName = "export";
constexpr const char* kOwnerFile = "owner.json";

[[noreturn]] void fail(const fs::path& what, const std::string& why) {
  throw CliError(kUsage, "cannot export to '" + what.string() + "': " + why);
}

std::string boot_id() {
  try {
    std::string s = read_file("/proc/sys/kernel/random/boot_id", 4096);
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  } catch (const std::exception&) {
    return {};
  }
}

// Start time of a process in clock ticks since boot (/proc/<pid>/stat field
// 22), so a reused pid is told apart from the process that made a folder.
long long start_ticks(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = stat.rfind(')');  // the command name may hold spaces
  if (paren == std::string::npos) return -1;
  std::istringstream rest(stat.substr(paren + 1));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i)
    if (i == 22) return std::strtoll(field.c_str(), nullptr, 10);
  return -1;
}

json owner_record() {
  const long pid = ::getpid();
  return {{"ibrflow_export_temp", 1},
          {"pid", pid},
          {"host", host_name()},
          {"boot_id", boot_id()},
          {"start_ticks", start_ticks(pid)}};
}

// True only for a temp folder this program made (its owner.json says so)
// whose maker is gone: same host, and another boot, a dead pid or a pid now
// held by a younger process.
bool abandoned(const fs::path& dir) {
  std::error_code ec;
  if (fs::symlink_status(dir, ec).type() != fs::file_type::directory || ec) return false;
  if (fs::symlink_status(dir / kOwnerFile, ec).type() != fs::file_type::regular || ec) return false;
  try {
    const json o = parse_json(read_file(dir / kOwnerFile, 4096), (dir / kOwnerFile).string());
    if (o.value("ibrflow_export_temp", 0) != 1 || o.value("host", "") != host_name()) return false;
    const long pid = o.at("pid").get<long>();
    if (o.value("boot_id", "") != boot_id()) return true;
    if (!process_alive(pid)) return true;
    return pid != ::getpid() && start_ticks(pid) != o.at("start_ticks").get<long long>();
  } catch (const std::exception&) {
    return false;  // not ours beyond doubt
  }
}

void remove_abandoned(const fs::path& out) {
  std::error_code ec;
  const std::string prefix = "." + std::string(kTempName) + "-";
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) == 0 && abandoned(it->path())) {
      std::error_code rm;
      fs::remove_all(it->path(), rm);
    }
  }
}

// Puts `fresh` at `dst`; an existing `dst` ends up at `fresh` for removal.
void swap_into_place(const fs::path& fresh, const fs::path& dst) {
  if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, dst.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno == EEXIST && ::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, dst.c_str(), RENAME_EXCHANGE) == 0) return;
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
        fs::create_directory(tmp);
        write_file_atomic(tmp / kOwnerFile, owner_record().dump() + "\n", false);
        fs::copy(src, tmp / "data", fs::copy_options::recursive);
        fs::create_directories(dst.parent_path());
      } catch (const fs::filesystem_error& e) {
        fs::remove_all(tmp, ec);
        fail(dst, e.code().message());
      } catch (const std::runtime_error& e) {  // the owner record
        fs::remove_all(tmp, ec);
        fail(dst, e.what());
      }
      try {
        swap_into_place(tmp / "data", dst);
      } catch (...) {
        fs::remove_all(tmp, ec);
        throw;
      }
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

json export_run(const fs::path& out, const Graph& g, const std::vector<std::string>& to, const RunResult& res,
                std::vector<Exported>& exported) {
  std::vector<const NodeStats*> finished;
  for (const auto& id : export_targets(g, to))
    if (const NodeStats* s = res.find(id); s && (s->state == NodeState::Done || s->state == NodeState::Cached))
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
