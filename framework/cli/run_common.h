// Pieces `ibrflow run` and `ibrflow sweep` share: checks, folders, the
// executor call and the summary line.
#pragma once

#include "cli.h"
#include "progress.h"

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::cli {

// The graph after --set and validation with its diagnostics printed; throws
// CliError(kInvalid) with the diagnostics when it does not validate; unknown
// --to nodes are usage errors.
Graph load_for_run(const Registry& reg, const fs::path& file, const std::vector<std::string>& sets,
                   const std::vector<std::string>& targets);

// Throws CliError(kUsage) naming the option, the unknown node and the nodes the graph has.
void check_nodes_exist(const Graph& g, const std::vector<std::string>& ids, const char* option);

// <parent>/<graph id>, or <parent>/<file stem> when the id is empty or not a
// plain folder name; absolute.
fs::path default_out_dir(const Graph& g, const fs::path& graph_file, const fs::path& parent);

// Throws CliError(kUsage) naming the folder.
std::unique_ptr<Cache> open_cache(const fs::path& dir_or_empty);

// Runs with progress; CacheLocked becomes CliError(kLocked) and GraphInvalid
// (an input without a value, an unreadable input file) CliError(kUsage).
RunResult execute(const Registry& reg, Cache& cache, const Graph& g, const RunOptions& ro, Progress& progress,
                  const fs::path& graph_file);

std::string plural(std::size_t n, const std::string& what);
// "graph 'g': 5 nodes: 3 done, 2 cached in 0.02 s"
std::string summary_line(const Graph& g, const RunResult& r);

// Makes `dir` (an export or sweep folder) and proves it writable by creating
// a file in it, so an unusable --out stops the command before anything runs;
// throws CliError(kUsage) naming `what` and the folder.
void prepare_out_dir(const fs::path& dir, const std::string& what);
// The same for a file that will be written later (--report): an existing
// target must be a regular file (or a link to one), its folder writable.
void check_writable_file(const fs::path& file, const std::string& what);

// Writes atomically; throws CliError(kUsage) naming `what` and the file.
void write_text_or_fail(const fs::path& file, const std::string& text, const std::string& what);

}  // namespace ibrflow::cli
