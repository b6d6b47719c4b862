// Copies run outputs out of the cache into a user folder.
#pragma once

#include "ibrflow/executor.h"
#include "ibrflow/graph.h"

#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::cli {

struct Exported {
  std::string node;
  std::string port;
  std::filesystem::path dir;
};

// Copies every output of each node into <out>/<node>/<port>/. Each port is
// copied to a temp folder in <out> and renamed into place, replacing an older
// export, so a reader never sees a half-copied folder. Throws CliError(kUsage)
// naming the folder on failure.
std::vector<Exported> export_outputs(const std::filesystem::path& out, const std::vector<const NodeStats*>& nodes);

// The nodes whose outputs the user asked for: `to`, else every sink and the
// graph's "exports", in graph order.
std::vector<std::string> export_targets(const Graph& g, const std::vector<std::string>& to);

// Exports the targets of `res` that finished (done or cached) into `out` and
// returns the run report with "out" and "exported" added; `exported` gets the
// port folders.
json export_run(const std::filesystem::path& out, const Graph& g, const std::vector<std::string>& to,
                const RunResult& res, std::vector<Exported>& exported);

}  // namespace ibrflow::cli
