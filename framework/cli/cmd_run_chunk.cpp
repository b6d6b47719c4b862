// `ibrflow run-chunk`: one job of a graph (a node, one chunk of a chunked
// node, or its merge) against a cache that holds its upstream entries: what
// a cluster job runs. No export: the cache is the output.
#include "cli.h"
#include "run_common.h"
#include "signals.h"

#include "ibrflow/jobs.h"

#include <oneapi/tbb/global_control.h>
#include <spdlog/spdlog.h>

#include <iostream>

namespace ibrflow::cli {

int cmd_run_chunk(const Registry& reg, const RunChunkOptions& o) {
  const Graph g = load_for_run(reg, o.graph, o.sets, {});
  check_nodes_exist(g, {o.node}, "--node");
  const std::unique_ptr<Cache> cache = open_cache(o.cache);
  JobSpec job;
  job.node = o.node;
  job.chunk_size = o.chunk_size;
  if (o.merge && o.chunk >= 0) throw CliError(kUsage, "--chunk and --merge: give one (a chunk, or the merge)");
  job.part = o.merge ? JobSpec::Part::Merge : o.chunk >= 0 ? JobSpec::Part::Chunk : JobSpec::Part::Whole;
  job.chunk = o.chunk;
  std::optional<oneapi::tbb::global_control> limit;
  if (o.jobs > 0) limit.emplace(oneapi::tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(o.jobs));
  CancelToken token;
  Progress progress(false);
  SignalWatch watch(token, progress);
  RunOptions ro;
  ro.cancel = &token;
  if (o.force) ro.force.insert(o.node);
  JobResult r;
  try {
    r = run_job(reg, *cache, g, job, ro);
  } catch (const JobNotReady& e) {
    throw CliError(kNotReady, o.graph.string() + ": " + e.what());
  } catch (const GraphInvalid& e) {
    throw CliError(kUsage, o.graph.string() + ": " + e.what());
  }
  const std::string what = "node '" + o.node + "'" +
                           (job.part == JobSpec::Part::Chunk   ? ", chunk " + std::to_string(o.chunk)
                            : job.part == JobSpec::Part::Merge ? ", merge"
                                                               : std::string());
  json out = {{"node", o.node},
              {"part", job.part == JobSpec::Part::Chunk   ? "chunk"
                       : job.part == JobSpec::Part::Merge ? "merge"
                                                          : "whole"},
              {"state", to_string(r.stats.state)},
              {"key", r.stats.key},
              {"wall_s", r.stats.wall_s},
              {"chunks", r.chunks}};
  if (job.part == JobSpec::Part::Chunk) out["chunk"] = o.chunk;
  if (!r.note.empty()) out["note"] = r.note;
  if (!r.stats.error.empty()) out["error"] = r.stats.error;
  if (o.json) std::cout << out.dump(2) << "\n" << std::flush;
  if (!r.stats.error.empty()) std::cerr << "ibrflow: " << r.stats.error << "\n";
  std::cerr << "ibrflow: " << what << ": " << to_string(r.stats.state)
            << (r.note.empty() ? std::string() : " (" + r.note + ")") << " in " << r.stats.wall_s << " s\n";
  if (r.stats.state == NodeState::Cancelled || token.cancelled()) return kCancelled;
  return r.stats.state == NodeState::Done || r.stats.state == NodeState::Cached ? kOk : kFailed;
}

}  // namespace ibrflow::cli
