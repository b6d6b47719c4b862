// Copies run outputs out of the cache into a user folder.
#pragma once

#include "ibrflow/executor.h"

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
std::vector<Exported> export_outputs(const std::filesystem::path& out,
                                     const std::vector<const NodeStats*>& nodes);

}  // namespace ibrflow::cli
