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

int cmd_run(const Registry& reg, const RunCmdOptions& o) {
  std::optional<Graph> loaded = load_for_run(reg, o.graph, o.sets, o.targets);
  if (!loaded) return kInvalid;
  const Graph& g = *loaded;
  check_nodes_exist(g, {o.force.begin(), o.force.end()}, "--force");

  const fs::path out = o.out.empty() ? default_out_dir(g, o.graph, "out") : fs::absolute(o.out);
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
  ro.cancel = &token;
  const RunResult res = execute(reg, *cache, g, ro, progress, o.graph);

  std::vector<Exported> exported;
  const json report = export_run(out, g, o.targets, res, exported);
  const std::string text = report.dump(2) + "\n";
  write_text_or_fail(out / "run_report.json", text, "run report");
  if (!o.report.empty()) write_text_or_fail(o.report, text, "run report");
  if (o.json) std::cout << text << std::flush;

  progress.note(summary_line(g, res));
  progress.note("outputs: " + out.string() + " (" + plural(exported.size(), "port folder") +
                " and run_report.json)");
  if (res.cancelled || token.cancelled()) return kCancelled;
  return res.ok() ? kOk : kFailed;
}

}  // namespace ibrflow::cli
