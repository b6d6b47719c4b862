// `ibrflow`: list node types, validate and run graphs from the shell.
#include "cli.h"

#include "ibrflow/fsutil.h"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <optional>
#include <set>

namespace {

using namespace ibrflow;
using namespace ibrflow::cli;

constexpr const char* kFooter = R"(Exit codes:
  0  success
  1  usage or I/O error (bad option or --set, unknown target, unreadable file)
  2  invalid graph (every diagnostic is printed)
  3  one or more nodes failed (the others still ran and were cached); for
     sweep: one or more configurations failed (the others still ran)
  4  cancelled (Ctrl-C or SIGTERM; a second Ctrl-C exits at once)
  5  the cache is locked by another live run (see --force-unlock)
  6  run-chunk: what the job needs is not in the cache yet (its upstream jobs
     have not finished, or failed)
  7  submit, status, cancel: the cluster's commands are missing or refused

Environment:
  IBRFLOW_PLUGIN_PATH  ':'-separated plugin folders, searched after --plugin-dir
                       and the folder installed with this binary
  IBRFLOW_CACHE        cache folder (default $XDG_CACHE_HOME/ibrflow or ~/.cache/ibrflow)
  IBRFLOW_PLUGIN_INDEX what each plugin registered, so a command opens only the
                       plugins it needs (default $XDG_CACHE_HOME/ibrflow-plugins.json
                       or ~/.cache/ibrflow-plugins.json; off: open them all)

See docs/CLI.md for examples.)";

// Without `needs`, every plugin is opened (listing them all, help); with
// them, only those the plugin index says provide them.
Registry load_registry(const std::vector<fs::path>& dirs, bool verbose,
                       const std::optional<PluginNeeds>& needs = std::nullopt) {
  Registry reg;
  std::vector<fs::path> all = dirs;
  for (const auto& d : default_plugin_dirs()) all.push_back(d);
  if (needs)
    reg.load_plugins_for(*needs, all, default_plugin_index());
  else
    reg.load_plugins(all);
  if (verbose) {
    for (const auto& d : reg.searched_dirs()) spdlog::debug("searched plugin folder {}", d.string());
    for (const auto& p : reg.plugins())
      spdlog::debug("plugin {} ({}): {}", p.name, p.file.string(),
                    p.state == PluginState::Loaded      ? "loaded"
                    : p.state == PluginState::NotOpened ? "not opened (nothing this command needs, by the index)"
                                                        : "load error: " + p.error);
  }
  return reg;
}

// The node types a graph file names. Nothing when the file does not parse:
// then every plugin is opened and the graph loader reports the file.
std::optional<PluginNeeds> needs_of_graph(const fs::path& graph) {
  try {
    const json g = json::parse(read_file(graph));
    PluginNeeds n;
    for (const auto& [id, node] : g.at("nodes").items()) n.types.insert(node.at("type").get<std::string>());
    return n;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// A submission's graph, as `submit --continue` and `status` load it.
std::optional<PluginNeeds> needs_of_submission(const fs::path& dir) {
  try {
    return needs_of_graph(json::parse(read_file(dir / "submission.json")).at("graph").get<std::string>());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void setup_logging(bool verbose) {
  if (spdlog::get("ibrflow")) return;  // already set up for a plugin command lookup
  // Node warnings go through the default logger; stdout must stay clean for --json.
  auto log = spdlog::stderr_color_mt("ibrflow");
  log->set_pattern("%^%l%$: %v");
  log->set_level(verbose ? spdlog::level::debug : spdlog::level::warn);
  spdlog::set_default_logger(log);
}

// Plugin commands (`ibrflow scene info ...`) take the rest of the command
// line as they get it, so they are found before CLI11 parses anything.
struct PreScan {
  std::vector<fs::path> plugin_dirs;
  bool verbose = false, help = false;
  int word = 0;  // index of the first non-option word, 0 if none
};

PreScan prescan(int argc, char** argv) {
  PreScan p;
  for (int i = 1; i < argc && !p.word; ++i) {
    const std::string a = argv[i];
    if (a == "--plugin-dir" && i + 1 < argc)
      p.plugin_dirs.emplace_back(argv[++i]);
    else if (a.rfind("--plugin-dir=", 0) == 0)
      p.plugin_dirs.emplace_back(a.substr(13));
    else if (a == "-v" || a == "--verbose")
      p.verbose = true;
    else if (a == "-h" || a == "--help")
      p.help = true;
    else if (!a.empty() && a[0] != '-')
      p.word = i;
  }
  return p;
}

std::string plugin_commands_help(const Registry& reg) {
  std::string s;
  for (const CommandSpec* c : reg.commands())
    s += "  " + c->name + " " + c->usage + "\n      " + c->doc + " (plugin " + c->plugin + ")\n";
  return s.empty() ? s : "Plugin commands:\n" + s + "\n";
}

// Options shared by `validate` and `run`.
void add_graph_options(CLI::App* sub, fs::path& graph, std::vector<std::string>& sets, bool& json) {
  sub->add_option("GRAPH", graph, "graph file (.json)")->required();
  sub->add_option("--set", sets,
                  "override a param (node.param=value) or a graph input (input=value); "
                  "the value is JSON, or else a string")
      ->type_name("ASSIGN");
  sub->add_flag("--json", json, "machine-readable output on stdout");
}

int run_main(int argc, char** argv) {
  const PreScan pre = prescan(argc, argv);
  std::string footer = kFooter;
  if (pre.word) {
    const std::string word = argv[pre.word];
    static const std::set<std::string> builtin = {"nodes",     "describe", "validate", "run",   "sweep",
                                                  "run-chunk", "submit",   "status",   "cancel"};
    if (!builtin.count(word)) {
      setup_logging(pre.verbose);
      const Registry reg = load_registry(pre.plugin_dirs, pre.verbose, PluginNeeds{{}, {word}});
      if (const CommandSpec* c = reg.find_command(word))
        return c->run(std::vector<std::string>(argv + pre.word + 1, argv + argc));
    }  // else CLI11 reports the unknown word
  } else if (pre.help) {
    footer = plugin_commands_help(load_registry(pre.plugin_dirs, false)) + footer;
  }

  CLI::App app{"ibrflow: run cached dataflow graphs of plugin node types", "ibrflow"};
  app.footer(footer);
  app.set_version_flag("--version", std::string("ibrflow ") + IBRFLOW_VERSION);
  app.require_subcommand(1);
  // Lets global options follow the subcommand: `ibrflow run g.json -v`.
  app.fallthrough();

  std::vector<fs::path> plugin_dirs;
  bool verbose = false;
  app.add_option("--plugin-dir", plugin_dirs, "load plugins from DIR first (repeatable)")->type_name("DIR");
  app.add_flag("-v,--verbose", verbose, "say what is loaded, looked up and written");

  NodesOptions nodes_o;
  auto* nodes = app.add_subcommand("nodes", "list node types by plugin, and plugin load status");
  nodes->add_flag("--json", nodes_o.json, "one JSON object on stdout");

  DescribeOptions desc_o;
  auto* describe = app.add_subcommand("describe", "show one node type in full");
  describe->add_option("TYPE", desc_o.type, "node type id, e.g. test.add")->required();
  describe->add_flag("--json", desc_o.json, "one JSON object on stdout");

  ValidateOptions val_o;
  auto* validate = app.add_subcommand("validate", "check a graph against the loaded node types");
  add_graph_options(validate, val_o.graph, val_o.sets, val_o.json);

  RunCmdOptions run_o;
  auto* run = app.add_subcommand("run", "validate and run a graph, then export its outputs");
  add_graph_options(run, run_o.graph, run_o.sets, run_o.json);
  run->add_option("--to", run_o.targets, "run only what NODE needs (repeatable; default: every sink)")
      ->type_name("NODE");
  run->add_option("--out", run_o.out, "export folder (default ./out/<graph id or file stem>)")->type_name("DIR");
  run->add_option("--cache", run_o.cache,
                  "cache folder (default $IBRFLOW_CACHE, $XDG_CACHE_HOME/ibrflow, ~/.cache/ibrflow)")
      ->type_name("DIR");
  run->add_option("--force", run_o.force, "recompute NODE even if cached (repeatable)")->type_name("NODE");
  run->add_option("--jobs,-j", run_o.jobs, "nodes and threads at once (default: all cores)")
      ->check(CLI::Range(0, 4096))
      ->type_name("N");
  run->add_flag("--force-unlock", run_o.force_unlock, "take the cache even if another run seems to hold it");
  run->add_option("--report", run_o.report, "also write the run report to FILE")->type_name("FILE");
  run->add_flag("--retime", run_o.retime,
                "run timed nodes (renderers) again when their cached figures come from another run, and "
                "what they feed, so every frame time of this run is measured in it");

  run->add_option("--chunk-size", run_o.chunk_size,
                  "run nodes that are parallel over views in chunks of N views, each cached on its own "
                  "(0: whole; as cluster jobs run them)")
      ->check(CLI::Range(0, 1000000))
      ->type_name("N");

  RunChunkOptions chunk_o;
  auto* run_chunk = app.add_subcommand(
      "run-chunk", "run one job of a graph against the cache: a node, one chunk of a chunked node, or its merge");
  add_graph_options(run_chunk, chunk_o.graph, chunk_o.sets, chunk_o.json);
  run_chunk->add_option("--node", chunk_o.node, "the node")->required()->type_name("NODE");
  run_chunk->add_option("--chunk", chunk_o.chunk, "chunk index (a chunked node's job array task)")
      ->check(CLI::Range(0, 100000000))
      ->type_name("I");
  run_chunk->add_flag("--merge", chunk_o.merge, "merge the node's chunks into its entry");
  run_chunk->add_option("--chunk-size", chunk_o.chunk_size, "items per chunk (default: the node type's)")
      ->check(CLI::Range(0, 1000000))
      ->type_name("N");
  run_chunk->add_option("--cache", chunk_o.cache, "cache folder (default as for run)")->type_name("DIR");
  run_chunk->add_option("--jobs,-j", chunk_o.jobs, "threads (default: all cores)")
      ->check(CLI::Range(0, 4096))
      ->type_name("N");
  run_chunk->add_flag("--force", chunk_o.force, "recompute even if cached");

  SubmitOptions submit_o;
  auto* submit = app.add_subcommand("submit", "run a graph as cluster jobs (SLURM job arrays chained by afterok)");
  submit->add_option("GRAPH", submit_o.graph, "graph file (.json)");
  submit->add_option("--set", submit_o.sets, "as for run")->type_name("ASSIGN");
  submit->add_option("--to", submit_o.targets, "submit only what NODE needs (repeatable)")->type_name("NODE");
  submit->add_option("--engine", submit_o.engine, "cluster engine: slurm")->type_name("ENGINE");
  submit->add_option("--cache", submit_o.cache, "cache folder on a file system every host shares")->type_name("DIR");
  submit
      ->add_option("--dir", submit_o.dir,
                   "submission folder: scripts, logs, job ids (default <cache>/submissions/<graph>-<time>)")
      ->type_name("DIR");
  submit->add_option("--chunk-size", submit_o.chunk_size, "items per chunk (default: each node type's)")
      ->check(CLI::Range(0, 1000000))
      ->type_name("N");
  submit->add_option("--partition", submit_o.partition, "SLURM partition")->type_name("NAME");
  submit
      ->add_option("--gpus", submit_o.gpus,
                   "render jobs ask for a GPU: auto (where the cluster has one, by sinfo), yes, no (EGL renders on "
                   "the CPU)")
      ->check(CLI::IsMember({"auto", "yes", "no"}))
      ->type_name("auto|yes|no");
  submit->add_flag("--dry-run", submit_o.dry_run, "print the job scripts and their dependencies; submit nothing");
  submit->add_flag("--json", submit_o.json, "the submitted jobs as JSON on stdout");
  std::string resume_dir;
  submit->add_option("--continue", resume_dir, "the next round of submission DIR (what a continuation job runs)")
      ->type_name("DIR");

  SubmissionOptions status_o, cancel_o;
  auto* status = app.add_subcommand("status", "jobs of a submission (SLURM's states) and its nodes (the cache's)");
  status->add_option("DIR", status_o.dir, "submission folder")->required();
  status->add_flag("--json", status_o.json, "one JSON object on stdout");
  auto* cancel = app.add_subcommand("cancel", "cancel every job of a submission (scancel)");
  cancel->add_option("DIR", cancel_o.dir, "submission folder")->required();

  SweepCmdOptions sweep_o;
  auto* sweep = app.add_subcommand("sweep",
                                   "run a graph once per combination of swept param values, one cache for all; "
                                   "export each and tabulate their metrics");
  add_graph_options(sweep, sweep_o.graph, sweep_o.sets, sweep_o.json);
  sweep
      ->add_option("--sweep", sweep_o.sweeps,
                   "vary a param: NAME=node.param=v1,v2,... (or NAME=input=...); NAME=v1,v2,... "
                   "replaces the values of the graph's sweep NAME (repeatable)")
      ->type_name("SPEC");
  sweep
      ->add_option("--to", sweep_o.targets,
                   "run only what NODE needs (repeatable; default: every sink and the graph's exports)")
      ->type_name("NODE");
  sweep->add_option("--out", sweep_o.out, "sweep folder (default ./out/<graph id or file stem>-sweep)")
      ->type_name("DIR");
  sweep->add_option("--cache", sweep_o.cache, "cache folder (default as for run)")->type_name("DIR");
  sweep->add_option("--jobs,-j", sweep_o.jobs, "nodes and threads at once (default: all cores)")
      ->check(CLI::Range(0, 4096))
      ->type_name("N");
  sweep->add_flag("--force-unlock", sweep_o.force_unlock, "take the cache even if another run seems to hold it");
  sweep->add_flag("--retime", sweep_o.retime,
                  "measure every timed node in this sweep: cached figures of earlier runs are re-timed once");
  sweep->add_flag("--allow-mixed-timing", sweep_o.allow_mixed_timing,
                  "keep configurations whose frame times come from other runs (flagged in timing_mixed) "
                  "instead of failing them");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kOk : kUsage;
  }

  setup_logging(verbose);
  std::optional<PluginNeeds> needs;  // nodes: all of them
  if (*describe) needs = PluginNeeds{{desc_o.type}, {}};
  if (*validate) needs = needs_of_graph(val_o.graph);
  if (*run) needs = needs_of_graph(run_o.graph);
  if (*sweep) needs = needs_of_graph(sweep_o.graph);
  if (*run_chunk) needs = needs_of_graph(chunk_o.graph);
  if (*submit) needs = resume_dir.empty() ? needs_of_graph(submit_o.graph) : needs_of_submission(resume_dir);
  if (*status) needs = needs_of_submission(status_o.dir);
  if (*cancel) needs = PluginNeeds{};
  const Registry reg = load_registry(plugin_dirs, verbose, needs);
  if (*nodes) return cmd_nodes(reg, nodes_o);
  if (*describe) return cmd_describe(reg, desc_o);
  if (*validate) return cmd_validate(reg, val_o);
  if (*sweep) return cmd_sweep(reg, sweep_o);
  if (*run_chunk) return cmd_run_chunk(reg, chunk_o);
  if (*submit) {
    submit_o.plugin_dirs = plugin_dirs;
    if (!resume_dir.empty()) {
      submit_o.resume = true;
      submit_o.dir = resume_dir;
    } else if (submit_o.graph.empty()) {
      throw CliError(kUsage, "submit: give GRAPH (or --continue DIR)");
    }
    return cmd_submit(reg, submit_o);
  }
  if (*status) return cmd_status(reg, status_o);
  if (*cancel) return cmd_cancel(cancel_o);
  return cmd_run(reg, run_o);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const CliError& e) {
    if (!e.printed) std::cerr << "ibrflow: " << e.what() << "\n";
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "ibrflow: " << e.what() << "\n";
    return kUsage;
  }
}
