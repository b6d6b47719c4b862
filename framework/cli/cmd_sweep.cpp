// `ibrflow sweep`: one run per configuration of the swept params, all against
// one cache (so a configuration recomputes only downstream of what it
// changes), each exported as `ibrflow run` exports, tabulated in sweep.json
// and sweep.csv.
#include "cli.h"
#include "export.h"
#include "progress.h"
#include "run_common.h"
#include "signals.h"

#include "ibrflow/provenance.h"
#include "ibrflow/sweep.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <map>

namespace ibrflow::cli {
namespace {

std::string sweep_names(const Graph& g) {
  std::string s;
  for (const auto& w : g.sweeps) s += (s.empty() ? "" : ", ") + w.name;
  return s.empty() ? "none" : s;
}

GraphSweep* find_sweep(Graph& g, const std::string& name) {
  for (auto& s : g.sweeps)
    if (s.name == name) return &s;
  return nullptr;
}

bool valid_sweep_name(const std::string& n) {
  return !n.empty() && n.find_first_not_of(
                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                           "0123456789_-") == std::string::npos;
}

// "NAME=node.param=v1,v2" adds or replaces a sweep; "NAME=v1,v2" gives a sweep
// of the file new values. The target is whatever precedes a second '=' that
// no value syntax (comma, quote, bracket) comes before.
void merge_sweep_option(Graph& g, const Registry& reg, const std::string& spec) {
  const std::string where = "--sweep '" + spec + "': ";
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw CliError(kUsage, where +
                               "expected NAME=node.param=v1,v2,... or, for a sweep of the "
                               "graph file, NAME=v1,v2,...");
  const std::string name = spec.substr(0, eq), rest = spec.substr(eq + 1);
  if (!valid_sweep_name(name)) throw CliError(kUsage, where + "sweep names may hold only letters, digits, '_' and '-'");
  std::string param, text = rest;
  const auto eq2 = rest.find('=');
  if (eq2 != std::string::npos && rest.substr(0, eq2).find_first_of(",\"[{") == std::string::npos) {
    param = rest.substr(0, eq2);
    text = rest.substr(eq2 + 1);
  }
  GraphSweep* s = find_sweep(g, name);
  if (param.empty()) {
    if (!s)
      throw CliError(kUsage, where + "graph '" + g.id + "' has no sweep '" + name + "' (sweeps: " + sweep_names(g) +
                                 "); name the param: " + name + "=node.param=" + rest);
    param = s->param;
  }
  std::vector<json> values;
  for (const auto& t : split_sweep_values(text)) {
    try {
      values.push_back(param_value_from_text(g, reg, param, t));
    } catch (const std::invalid_argument& e) {
      throw CliError(kUsage, where + "'" + param + "': " + e.what());
    }
  }
  if (s) {
    s->param = param;
    s->values = std::move(values);
  } else {
    g.sweeps.push_back({name, param, std::move(values)});
  }
}

// The command-line sweeps are checked by the graph's own rules; what is wrong
// with them is the caller's to fix, so it is a usage error.
void check_merged_sweeps(const Graph& g, const Registry& reg, const fs::path& file) {
  Graph copy = g;
  std::vector<Diagnostic> errors;
  for (auto& d : validate_graph(copy, reg).diagnostics)
    if (d.level == Diagnostic::Level::Error) errors.push_back(std::move(d));
  if (errors.empty()) return;
  print_diagnostics(file, errors);
  throw CliError(kUsage, file.string() + ": bad --sweep (see above)");
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string describe(const SweepConfig& c) {
  std::string s;
  for (const auto& [k, v] : c.values.items()) s += (s.empty() ? "" : " ") + k + "=" + value_text(v);
  return s;
}

std::string config_dir_name(std::size_t index) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%03zu", index);
  return buf;
}

std::string first_error(const RunResult& r) {
  for (const auto& n : r.nodes)
    if (n.state == NodeState::Failed) return "node '" + n.node + "': " + n.error;
  for (const auto& n : r.nodes)
    if (!n.error.empty()) return "node '" + n.node + "': " + n.error;
  return r.cancelled ? "cancelled" : "";
}

json state_counts(const RunResult& r) {
  std::map<std::string, int> n;
  for (const auto& s : r.nodes) ++n[std::string(to_string(s.state))];
  json j = json::object();
  for (const auto& [k, v] : n) j[k] = v;
  return j;
}

struct Context {
  const Registry& reg;
  Cache& cache;
  const Graph& base;
  const SweepCmdOptions& opt;
  const fs::path& out;
  Progress& progress;
  CancelToken& token;
  std::string run_id;                 // one run for every configuration: their frame times compare
  std::vector<TimingSource>* timing;  // of the configurations so far
};

// The frame times of one configuration's exported outputs (their producer
// records' timing_sources), checked with those of the configurations before
// it: one table must not set a time of an earlier run, or another machine,
// beside this sweep's.
TimingCheck timing_of(const std::vector<Exported>& exported, std::vector<TimingSource>& sweep_sources) {
  std::vector<TimingSource> row;
  for (const auto& e : exported) {
    try {
      const Artifact a = Artifact::open(e.dir);
      if (a.meta().contains("producer"))
        for (auto& s : timing_sources(a.meta()["producer"])) row.push_back(std::move(s));
    } catch (const std::exception&) {
      // An unreadable export is reported when its numbers are read.
    }
  }
  std::vector<TimingSource> all = sweep_sources;
  all.insert(all.end(), row.begin(), row.end());
  TimingCheck check = check_timing(all);
  if (!check.mixed) sweep_sources = check.sources;
  TimingCheck own = check_timing(row);
  own.mixed = check.mixed;
  own.message = check.message;
  return own;
}

// Runs one configuration; a failure of this configuration (invalid values, a
// node error, an unreadable input) is recorded and the sweep goes on.
json run_configuration(const Context& c, const SweepConfig& cfg, SweepRow& row) {
  const fs::path dir = c.out / config_dir_name(cfg.index);
  json entry = {{"index", cfg.index}, {"values", cfg.values}, {"ok", false}, {"wall_s", 0.0}, {"dir", dir.string()}};
  row.config = cfg;
  Graph g = c.base;
  std::string error;
  try {
    apply_configuration(g, c.reg, c.base.sweeps, cfg);
    const Validation v = validate_graph(g, c.reg);
    if (!v.ok()) error = v.summary();
  } catch (const std::invalid_argument& e) {
    error = e.what();
  }
  if (!error.empty()) {
    entry["error"] = error;
    return entry;
  }
  RunOptions ro;
  ro.targets = c.opt.targets;
  ro.jobs = c.opt.jobs;
  ro.force_unlock = c.opt.force_unlock;
  ro.cancel = &c.token;
  ro.run_id = c.run_id;
  ro.retime = c.opt.retime;
  RunResult res;
  try {
    res = execute(c.reg, c.cache, g, ro, c.progress, c.opt.graph);
  } catch (const CliError& e) {
    if (e.code != kUsage) throw;  // a locked cache stops every configuration
    entry["error"] = e.what();
    return entry;
  }
  std::vector<Exported> exported;
  const json report = export_run(dir, g, c.opt.targets, res, exported);
  write_text_or_fail(dir / "run_report.json", report.dump(2) + "\n", "run report");

  std::vector<ExportedPort> ports;
  for (const auto& e : exported) ports.push_back({e.node, e.port, e.dir});
  try {
    row.numbers = collect_numbers(ports);
  } catch (const std::exception& e) {
    error = std::string("reading exported numbers: ") + e.what();
  }
  const TimingCheck timing = timing_of(exported, *c.timing);
  entry["timing"] = timing.to_json();
  if (timing.mixed) {
    row.numbers["timing_mixed"] = 1;
    if (c.opt.allow_mixed_timing) {
      c.progress.note("\x1b[31mwarning: " + timing.message + " (kept: --allow-mixed-timing)\x1b[0m");
    } else if (error.empty()) {
      error = timing.message +
              "; their figures do not compare with this sweep's: rerun with --retime (re-times them once in "
              "this sweep) or --allow-mixed-timing";
    }
  }
  row.ok = res.ok() && !res.cancelled && error.empty();
  row.wall_s = res.wall_s;
  entry["ok"] = row.ok;
  entry["wall_s"] = res.wall_s;
  entry["nodes"] = state_counts(res);
  entry["metrics"] = row.numbers;
  if (error.empty()) error = first_error(res);
  if (!error.empty()) entry["error"] = error;
  c.progress.note(summary_line(g, res));
  return entry;
}

json sweeps_json(const Graph& g) {
  json j = json::object();
  for (const auto& s : g.sweeps) j[s.name] = {{"param", s.param}, {"values", s.values}};
  return j;
}

// Rewritten after every configuration, so a long sweep can be watched and a
// killed one still leaves the table of what finished.
void write_tables(const fs::path& out, json& doc, const Graph& g, const std::vector<SweepRow>& rows) {
  doc["summary"] = sweep_summary(rows);
  write_text_or_fail(out / "sweep.json", doc.dump(2) + "\n", "sweep report");
  write_text_or_fail(out / "sweep.csv", sweep_csv(g.sweeps, rows), "sweep table");
}

}  // namespace

namespace {

int sweep_graph(const Registry& reg, const SweepCmdOptions& o) {
  Graph g = load_for_run(reg, o.graph, o.sets, o.targets);
  for (const auto& s : o.sweeps) merge_sweep_option(g, reg, s);
  if (g.sweeps.empty())
    throw CliError(kUsage, o.graph.string() +
                               ": nothing to sweep: the graph has no \"sweeps\" and "
                               "no --sweep NAME=node.param=v1,v2,... was given");
  check_merged_sweeps(g, reg, o.graph);
  std::vector<SweepConfig> configs;
  try {
    configs = sweep_configurations(g.sweeps);
  } catch (const std::invalid_argument& e) {
    throw CliError(kUsage, o.graph.string() + ": " + e.what());
  }

  fs::path out = o.out.empty() ? default_out_dir(g, o.graph, "out") : fs::absolute(o.out);
  if (o.out.empty()) out += "-sweep";
  prepare_out_dir(out, "sweep");
  const std::unique_ptr<Cache> cache = open_cache(o.cache);

  Progress progress(::isatty(STDERR_FILENO) == 1);
  progress.capture_log();
  CancelToken token;
  SignalWatch watch(token, progress);
  std::vector<TimingSource> timing;
  const Context ctx{reg, *cache, g, o, out, progress, token, new_run_id(), &timing};

  json doc = {{"ibrflow_sweep", 1},
              {"graph", g.id},
              {"file", fs::absolute(o.graph).string()},
              {"run_id", ctx.run_id},
              {"host", this_machine().host},
              {"cpu_model", this_machine().cpu_model},
              {"sweeps", sweeps_json(g)},
              {"cancelled", false},
              {"configurations", json::array()}};
  std::vector<SweepRow> rows;
  std::size_t failed = 0;
  for (const auto& cfg : configs) {
    if (token.cancelled()) break;
    progress.note("configuration " + std::to_string(cfg.index + 1) + "/" + std::to_string(configs.size()) + " (" +
                  config_dir_name(cfg.index) + "): " + describe(cfg));
    rows.emplace_back();
    json entry = run_configuration(ctx, cfg, rows.back());
    if (!entry["ok"].get<bool>()) {
      ++failed;
      if (entry.contains("error")) progress.note("  configuration failed: " + entry["error"].get<std::string>());
    }
    doc["configurations"].push_back(std::move(entry));
    write_tables(out, doc, g, rows);
  }
  const bool cancelled = token.cancelled();
  doc["cancelled"] = cancelled;
  write_tables(out, doc, g, rows);
  if (o.json) std::cout << doc.dump(2) << "\n" << std::flush;

  progress.note("sweep of graph '" + g.id + "': " + plural(rows.size(), "configuration") + " run of " +
                std::to_string(configs.size()) + ", " + std::to_string(failed) + " failed");
  progress.note("table: " + (out / "sweep.csv").string() + " (and sweep.json, one folder per configuration)");
  if (cancelled) return kCancelled;
  return failed ? kFailed : kOk;
}

}  // namespace

int cmd_sweep(const Registry& reg, const SweepCmdOptions& o) {
  return json_failure_on_stop(o.json, [&] { return sweep_graph(reg, o); });
}

}  // namespace ibrflow::cli
