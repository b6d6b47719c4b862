// `ibrflow run`: validate, execute with the cache, export, report.
#include "cli.h"
#include "export.h"
#include "progress.h"
#include "run_common.h"
#include "signals.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <iostream>

namespace ibrflow::cli {

namespace {

int run_graph(const Registry& reg, const RunCmdOptions& o) {
  const Graph g = load_for_run(reg, o.graph, o.sets, o.targets);
  check_nodes_exist(g, {o.force.begin(), o.force.end()}, "--force");

  const fs::path out = o.out.empty() ? default_out_dir(g, o.graph, "out") : fs::absolute(o.out);
  // Before anything runs: an hour of work must not end in "cannot export".
  prepare_out_dir(out, "export");
  if (!o.report.empty()) check_writable_file(o.report, "run report");
  const std::unique_ptr<Cache> cache = open_cache(o.cache);

  Progress progress(::isatty(STDERR_FILENO) == 1);
  progress.capture_log();
  CancelToken token;
  SignalWatch watch(token, progress);

  RunOptions ro;
  ro.targets = o.targets;
  ro.force = o.force;
  ro.jobs = o.jobs;
  ro.force_unlock = o.force_unlock;
  ro.retime = o.retime;
  ro.chunk_size = o.chunk_size;
  ro.cancel = &token;
  const RunResult res = execute(reg, *cache, g, ro, progress, o.graph);

  std::vector<Exported> exported;
  const json report = export_run(out, g, o.targets, res, exported);
  const std::string text = report.dump(2) + "\n";
  write_text_or_fail(out / "run_report.json", text, "run report");
  if (!o.report.empty()) write_text_or_fail(o.report, text, "run report");
  if (o.json) std::cout << text << std::flush;

  progress.note(summary_line(g, res));
  progress.note("outputs: " + out.string() + " (" + plural(exported.size(), "port folder") + " and run_report.json)");
  if (res.cancelled || token.cancelled()) return kCancelled;
  return res.ok() ? kOk : kFailed;
}

}  // namespace

int cmd_run(const Registry& reg, const RunCmdOptions& o) {
  return json_failure_on_stop(o.json, [&] { return run_graph(reg, o); });
}

}  // namespace ibrflow::cli
