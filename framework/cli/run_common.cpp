#include "run_common.h"

#include "ibrflow/fsutil.h"

#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

namespace ibrflow::cli {

void check_nodes_exist(const Graph& g, const std::vector<std::string>& ids, const char* option) {
  for (const auto& id : ids) {
    if (g.find_node(id)) continue;
    std::string known;
    for (const auto& n : g.nodes) known += (known.empty() ? "" : ", ") + n.id;
    throw CliError(kUsage, std::string(option) + " '" + id + "': graph '" + g.id + "' has no node '" + id +
                               "' (nodes: " + known + ")");
  }
}

Graph load_for_run(const Registry& reg, const fs::path& file, const std::vector<std::string>& sets,
                   const std::vector<std::string>& targets) {
  LoadedGraph lg = load_graph(reg, file, sets);
  print_diagnostics(file, lg.diagnostics);
  if (!lg.ok)
    throw CliError(kInvalid, file.string() + ": the graph does not validate", diagnostics_json(lg.diagnostics), true);
  check_nodes_exist(lg.graph, targets, "--to");
  return std::move(lg.graph);
}

fs::path default_out_dir(const Graph& g, const fs::path& graph_file, const fs::path& parent) {
  // A graph id is free text; only one that is a plain folder name may pick the folder.
  const bool id_is_name = !g.id.empty() && g.id != "." && g.id != ".." && g.id.find('/') == std::string::npos;
  return fs::absolute(parent / (id_is_name ? fs::path(g.id) : graph_file.stem()));
}

fs::path default_cache_dir() {
  try {
    return ibrflow::default_cache_dir();
  } catch (const std::runtime_error& e) {
    throw CliError(kUsage, e.what());
  }
}

std::unique_ptr<Cache> open_cache(const fs::path& dir_or_empty) {
  const fs::path dir = dir_or_empty.empty() ? default_cache_dir() : dir_or_empty;
  std::unique_ptr<Cache> cache;
  try {
    cache = std::make_unique<Cache>(dir);
  } catch (const std::exception& e) {
    throw CliError(kUsage, "cannot use cache folder '" + dir.string() + "': " + e.what());
  }
  spdlog::debug("cache folder {}", cache->root().string());
  return cache;
}

RunResult execute(const Registry& reg, Cache& cache, const Graph& g, const RunOptions& ro, Progress& progress,
                  const fs::path& graph_file) {
  RunResult res;
  try {
    Executor ex(reg, cache);
    res = ex.run(g, ro, [&](const RunEvent& e) { progress.on_event(e); });
  } catch (const CacheLocked& e) {
    throw CliError(kLocked, e.what());
  } catch (const GraphInvalid& e) {
    // The graph already validated and the targets were checked, so what is
    // left is a graph input without a value or an input file that cannot be
    // read: things the caller fixes with --set, not by editing the graph.
    throw CliError(kUsage, graph_file.string() + ": " + e.what());
  }
  progress.close();
  return res;
}

std::string plural(std::size_t n, const std::string& what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

std::string summary_line(const Graph& g, const RunResult& r) {
  std::map<NodeState, int> n;
  for (const auto& s : r.nodes) ++n[s.state];
  std::string line = "graph '" + g.id + "': " + plural(r.nodes.size(), "node") + ":";
  bool first = true;
  for (auto st : {NodeState::Done, NodeState::Cached, NodeState::Failed, NodeState::Skipped, NodeState::Cancelled}) {
    if (!n[st]) continue;
    line += std::string(first ? " " : ", ") + std::to_string(n[st]) + " " + std::string(to_string(st));
    first = false;
  }
  char t[32];
  std::snprintf(t, sizeof t, " in %.2f s", r.wall_s);
  return line + t;
}

namespace {

std::string probe_write(const fs::path& dir) {
  const fs::path probe = dir / ("." + unique_name("write-test"));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return std::string("not writable: ") + std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

}  // namespace

void prepare_out_dir(const fs::path& dir, const std::string& what) {
  auto fail = [&](const std::string& why) {
    throw CliError(kUsage, "cannot use " + what + " folder '" + dir.string() + "': " + why);
  };
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec && !fs::is_directory(dir)) fail(ec.message());
  if (!fs::is_directory(dir, ec)) fail("it is a " + file_type_name(dir) + ", not a folder");
  if (const std::string why = probe_write(dir); !why.empty()) fail(why);
}

void check_writable_file(const fs::path& file, const std::string& what) {
  auto fail = [&](const std::string& why) {
    throw CliError(kUsage, "cannot write " + what + " '" + file.string() + "': " + why);
  };
  std::error_code ec;
  if (fs::exists(file, ec) && !fs::is_regular_file(file, ec))
    fail("it is a " + file_type_name(fs::canonical(file, ec)) +
         ", not a regular file (ibrflow replaces only regular files)");
  const fs::path dir = fs::absolute(file).parent_path();
  if (!fs::is_directory(dir, ec)) fail("folder '" + dir.string() + "' does not exist");
  if (const std::string why = probe_write(dir); !why.empty()) fail("folder '" + dir.string() + "' is " + why);
}

void write_text_or_fail(const fs::path& file, const std::string& text, const std::string& what) {
  try {
    write_file_atomic(file, text);
  } catch (const std::exception& e) {
    throw CliError(kUsage, what + ": " + e.what());
  }
}

}  // namespace ibrflow::cli
