// Shared pieces of the `ibrflow` command-line tool.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow/validate.h"

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ibrflow::cli {

namespace fs = std::filesystem;

// Scripts branch on these, so they are part of the interface (docs/CLI.md).
enum Exit : int {
  kOk = 0,
  kUsage = 1,      // bad arguments, unreadable or unwritable files
  kInvalid = 2,    // the graph does not validate
  kFailed = 3,     // one or more nodes failed
  kCancelled = 4,  // Ctrl-C / SIGTERM
  kLocked = 5,     // another live run holds the cache
  kNotReady = 6,   // run-chunk: upstream entries (or chunks, for a merge) are not in the cache
  kCluster = 7,    // submit, status, cancel: the cluster's commands are missing or refused
};

// Thrown by commands to stop with one line of explanation and an exit code.
// `diagnostics` (validation problems) go into the --json failure object;
// `printed` means stderr already has the explanation.
struct CliError : std::runtime_error {
  CliError(int code, const std::string& what, json diagnostics = json::array(), bool printed = false)
      : std::runtime_error(what), code(code), diagnostics(std::move(diagnostics)), printed(printed) {}
  int code;
  json diagnostics;
  bool printed;
};

// What `run --json` / `sweep --json` print on stdout when they stop early:
// {"ok": false, "exit": 2, "error": "...", "diagnostics": [...]}.
void print_json_failure(const CliError& e);
// Runs a --json command: if it stops with a CliError, stdout still gets the
// failure object before the error goes on to main.
template <class F>
int json_failure_on_stop(bool json, F&& run) {
  try {
    return run();
  } catch (const CliError& e) {
    if (json) print_json_failure(e);
    throw;
  }
}
// The diagnostics as --json prints them.
json diagnostics_json(const std::vector<Diagnostic>& diags);

struct NodesOptions {
  bool json = false;
};
struct DescribeOptions {
  std::string type;
  bool json = false;
};
struct ValidateOptions {
  fs::path graph;
  std::vector<std::string> sets;
  bool json = false;
};
struct RunCmdOptions {
  fs::path graph;
  std::vector<std::string> sets;
  std::vector<std::string> targets;
  std::set<std::string> force;
  fs::path out;    // empty: ./out/<graph id or file stem>
  fs::path cache;  // empty: default_cache_dir()
  fs::path report;
  int jobs = 0;
  bool json = false;
  bool force_unlock = false;
  bool retime = false;
  int chunk_size = 0;
};

struct SweepCmdOptions {
  fs::path graph;
  std::vector<std::string> sets;
  std::vector<std::string> sweeps;  // NAME=node.param=v1,v2,... or NAME=v1,v2,...
  std::vector<std::string> targets;
  fs::path out;    // empty: ./out/<graph id or file stem>-sweep
  fs::path cache;  // empty: default_cache_dir()
  int jobs = 0;
  bool json = false;
  bool force_unlock = false;
  bool retime = false;
  bool allow_mixed_timing = false;
};

struct RunChunkOptions {
  fs::path graph;
  std::vector<std::string> sets;
  std::string node;
  int chunk = -1;  // -1: the whole node (or --merge)
  bool merge = false;
  int chunk_size = 0;
  fs::path cache;
  int jobs = 0;
  bool force = false;
  bool json = false;
};

// ibrflow submit / status / cancel (cluster engines, framework/cli/slurm.cpp).
struct SubmitOptions {
  fs::path graph;
  std::vector<std::string> sets;
  std::vector<std::string> targets;
  std::string engine = "slurm";
  fs::path cache;
  fs::path dir;  // the submission folder; empty: <cache>/submissions/<graph id>-<time>
  int chunk_size = 0;
  std::string partition;
  // Jobs of node types that ask for a GPU (renderers): "auto" asks for it
  // where the cluster has one (sinfo), "yes" always, "no" never (EGL then
  // renders on the CPU).
  std::string gpus = "auto";
  std::vector<fs::path> plugin_dirs;
  bool dry_run = false;
  bool json = false;
  bool resume = false;  // --continue: the next round of the submission in `dir`
};
struct SubmissionOptions {
  fs::path dir;
  bool json = false;
};

int cmd_nodes(const Registry& reg, const NodesOptions& o);
int cmd_run_chunk(const Registry& reg, const RunChunkOptions& o);
int cmd_submit(const Registry& reg, const SubmitOptions& o);
int cmd_status(const Registry& reg, const SubmissionOptions& o);
int cmd_cancel(const SubmissionOptions& o);
int cmd_describe(const Registry& reg, const DescribeOptions& o);
int cmd_validate(const Registry& reg, const ValidateOptions& o);
int cmd_run(const Registry& reg, const RunCmdOptions& o);
int cmd_sweep(const Registry& reg, const SweepCmdOptions& o);

// A graph file after --set overrides and validation. A file that is not a
// graph at all yields one diagnostic holding the GraphParseError message.
struct LoadedGraph {
  Graph graph;
  std::vector<Diagnostic> diagnostics;
  bool ok = false;
};
// Throws CliError(kUsage) for an unreadable file or a bad --set.
LoadedGraph load_graph(const Registry& reg, const fs::path& file, const std::vector<std::string>& sets);
// "file: error: node 'x': ..." lines on stderr.
void print_diagnostics(const fs::path& file, const std::vector<Diagnostic>& diags);

// $IBRFLOW_CACHE, else $XDG_CACHE_HOME/ibrflow, else ~/.cache/ibrflow.
fs::path default_cache_dir();

}  // namespace ibrflow::cli
