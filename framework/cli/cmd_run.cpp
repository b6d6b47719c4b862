// `ibrflow run`: validate, execute with the cache, export, report.
#include "cli.h"
#include "export.h"
#include "progress.h"

#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"

#include <spdlog/spdlog.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace ibrflow::cli {
namespace {

// Touched from the signal handler, so it must be lock-free to be async-signal-safe.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_signal(int) {
  if (g_signals.fetch_add(1) == 0) return;
  // The user insists: no cleanup can be trusted to be quick, and the executor
  // never lets staging become a cache entry, so leaving now is safe.
  static const char msg[] = "\nibrflow: interrupted again, exiting now\n";
  [[maybe_unused]] auto n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
  ::_exit(kCancelled);
}

// The handler cannot call CancelToken::cancel() safely in every context
// (nor print), so a thread turns the flag into a cancel request.
class SignalWatch {
 public:
  SignalWatch(CancelToken& token, Progress& progress) : token_(token), progress_(progress) {
    g_signals = 0;
    for (int sig : {SIGINT, SIGTERM}) {
      struct sigaction old {};
      ::sigaction(sig, nullptr, &old);
      // A background job of a non-interactive shell ignores Ctrl-C; keep it that way.
      if (old.sa_handler == SIG_IGN) continue;
      struct sigaction sa {};
      sa.sa_handler = on_signal;
      ::sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, &old);
      saved_.push_back({sig, old});
    }
    thread_ = std::thread([this] { watch(); });
  }
  ~SignalWatch() {
    {
      std::lock_guard lk(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
    for (auto& [sig, old] : saved_) ::sigaction(sig, &old, nullptr);
  }
  SignalWatch(const SignalWatch&) = delete;
  SignalWatch& operator=(const SignalWatch&) = delete;

 private:
  void watch() {
    std::unique_lock lk(mu_);
    while (!cv_.wait_for(lk, std::chrono::milliseconds(20), [this] { return stop_; })) {
      if (g_signals.load() == 0 || token_.cancelled()) continue;
      token_.cancel();
      progress_.note("ibrflow: cancelling; running nodes stop at their next check "
                     "(Ctrl-C again exits at once)");
    }
  }

  CancelToken& token_;
  Progress& progress_;
  std::vector<std::pair<int, struct sigaction>> saved_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

void check_nodes_exist(const Graph& g, const std::vector<std::string>& ids, const char* option) {
  for (const auto& id : ids) {
    if (g.find_node(id)) continue;
    std::string known;
    for (const auto& n : g.nodes) known += (known.empty() ? "" : ", ") + n.id;
    throw CliError(kUsage, std::string(option) + " '" + id + "': graph '" + g.id +
                               "' has no node '" + id + "' (nodes: " + known + ")");
  }
}

// The nodes whose outputs the user asked for: --to, else every sink and the
// graph's "exports", in graph order.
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

std::string plural(std::size_t n, const std::string& what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

std::string summary_line(const Graph& g, const RunResult& r) {
  std::map<NodeState, int> n;
  for (const auto& s : r.nodes) ++n[s.state];
  std::string line = "graph '" + g.id + "': " + plural(r.nodes.size(), "node") + ":";
  bool first = true;
  for (auto st : {NodeState::Done, NodeState::Cached, NodeState::Failed, NodeState::Skipped,
                  NodeState::Cancelled}) {
    if (!n[st]) continue;
    line += std::string(first ? " " : ", ") + std::to_string(n[st]) + " " + std::string(to_string(st));
    first = false;
  }
  char t[32];
  std::snprintf(t, sizeof t, " in %.2f s", r.wall_s);
  return line + t;
}

void write_report(const fs::path& file, const std::string& text) {
  try {
    write_file_atomic(file, text);
  } catch (const std::exception& e) {
    throw CliError(kUsage, std::string("run report: ") + e.what());
  }
}

}  // namespace

fs::path default_cache_dir() {
  try {
    return ibrflow::default_cache_dir();
  } catch (const std::runtime_error& e) {
    throw CliError(kUsage, e.what());
  }
}

int cmd_run(const Registry& reg, const RunCmdOptions& o) {
  LoadedGraph lg = load_graph(reg, o.graph, o.sets);
  print_diagnostics(o.graph, lg.diagnostics);
  if (!lg.ok) return kInvalid;
  Graph& g = lg.graph;
  check_nodes_exist(g, o.targets, "--to");
  check_nodes_exist(g, {o.force.begin(), o.force.end()}, "--force");

  const fs::path cache_dir = o.cache.empty() ? default_cache_dir() : o.cache;
  // A graph id is free text; only one that is a plain folder name may pick the folder.
  const bool id_is_name = !g.id.empty() && g.id != "." && g.id != ".." &&
                          g.id.find('/') == std::string::npos;
  const fs::path out = fs::absolute(
      o.out.empty() ? fs::path("out") / (id_is_name ? fs::path(g.id) : o.graph.stem()) : o.out);
  std::optional<Cache> cache;
  try {
    cache.emplace(cache_dir);
  } catch (const std::exception& e) {
    throw CliError(kUsage, "cannot use cache folder '" + cache_dir.string() + "': " + e.what());
  }
  spdlog::debug("cache folder {}", cache->root().string());

  Progress progress(::isatty(STDERR_FILENO) == 1);
  progress.capture_log();
  CancelToken token;
  SignalWatch watch(token, progress);

  RunOptions ro;
  ro.targets = o.targets;
  ro.force = o.force;
  ro.jobs = o.jobs;
  ro.force_unlock = o.force_unlock;
  ro.cancel = &token;
  RunResult res;
  try {
    Executor ex(reg, *cache);
    res = ex.run(g, ro, [&](const RunEvent& e) { progress.on_event(e); });
  } catch (const CacheLocked& e) {
    throw CliError(kLocked, e.what());
  } catch (const GraphInvalid& e) {
    // The graph already validated and the targets were checked, so what is
    // left is a graph input without a value or an input file that cannot be
    // read: things the caller fixes with --set, not by editing the graph.
    throw CliError(kUsage, o.graph.string() + ": " + e.what());
  }
  progress.close();

  std::vector<const NodeStats*> finished;
  for (const auto& id : export_targets(g, o.targets))
    if (const NodeStats* s = res.find(id);
        s && (s->state == NodeState::Done || s->state == NodeState::Cached))
      finished.push_back(s);
  const std::vector<Exported> exported = export_outputs(out, finished);

  json report = res.to_json(g);
  json ex = json::object();
  for (const auto& e : exported) ex[e.node][e.port] = e.dir.string();
  report["out"] = out.string();
  report["exported"] = ex;
  const std::string text = report.dump(2) + "\n";
  write_report(out / "run_report.json", text);
  if (!o.report.empty()) write_report(o.report, text);
  if (o.json) std::cout << text << std::flush;

  for (const auto& e : exported) spdlog::debug("exported {}.{} to {}", e.node, e.port, e.dir.string());
  progress.note(summary_line(g, res));
  progress.note("outputs: " + out.string() + " (" + plural(exported.size(), "port folder") +
                " and run_report.json)");
  if (res.cancelled || token.cancelled()) return kCancelled;
  return res.ok() ? kOk : kFailed;
}

}  // namespace ibrflow::cli
