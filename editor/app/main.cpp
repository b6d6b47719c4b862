// ibrflow-editor [GRAPH]: the visual graph editor.
#include "app.h"
#include "script.h"
#include "window.h"

#include "ibrflow/cache.h"
#include "ibrflow/fsutil.h"

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>

namespace {

using namespace ibrflow;
using namespace ibrflow::editor;

int run_main(int argc, char** argv) {
  CLI::App cli{"ibrflow-editor: assemble, tune and run ibrflow graphs visually", "ibrflow-editor"};
  fs::path graph, script_file, screenshot, cache;
  std::vector<fs::path> plugin_dirs;
  int frames = 0, jobs = 0, width = 1600, height = 900;
  bool report = false, verbose = false, no_canvas_cache = false;
  cli.add_option("GRAPH", graph, "graph file to open (.json)");
  cli.add_option("--plugin-dir,--plugins", plugin_dirs,
                 "load plugins from DIR first (repeatable); "
                 "then the folder installed with this binary and IBRFLOW_PLUGIN_PATH")
      ->type_name("DIR");
  cli.add_option("--cache", cache, "cache folder (default: as `ibrflow run`, shared with it)");
  cli.add_option("--jobs", jobs, "nodes run in parallel (0: all cores)");
  cli.add_option("--script", script_file, "run the actions of FILE (see editor/app/script.h), then exit");
  cli.add_option("--screenshot", screenshot, "draw a few frames, write the window as PNG and exit");
  cli.add_option("--frames", frames, "exit after N frames");
  cli.add_flag("--report-frame-time", report, "print the median frame time (with --frames)");
  cli.add_option("--width", width, "window width")->check(CLI::Range(320, 8192));
  cli.add_option("--height", height, "window height")->check(CLI::Range(240, 8192));
  cli.add_flag("--no-canvas-cache", no_canvas_cache,
               "draw the canvas every frame instead of from a texture "
               "redrawn on change (for comparisons)");
  cli.add_flag("-v,--verbose", verbose, "log plugin loading");
  CLI11_PARSE(cli, argc, argv);

  auto log = spdlog::stderr_color_mt("ibrflow");
  log->set_pattern("%^%l%$: %v");
  log->set_level(verbose ? spdlog::level::debug : spdlog::level::warn);
  spdlog::set_default_logger(log);

  Registry reg;
  std::vector<fs::path> dirs = plugin_dirs;
  for (const auto& d : default_plugin_dirs()) dirs.push_back(d);
  reg.load_plugins(dirs);
  for (const auto& p : reg.plugins())
    if (p.state == PluginState::LoadError) spdlog::warn("plugin {} ({}): {}", p.name, p.file.string(), p.error);

  const bool batch = !script_file.empty() || !screenshot.empty() || frames > 0;
  AppOptions ao;
  ao.cache_dir = cache.empty() ? default_cache_dir() : cache;
  ao.jobs = jobs;
  ao.interactive = !batch;
  ao.canvas_cache = !no_canvas_cache;
  App app(reg, ao);
  if (!graph.empty()) {
    if (batch) {
      try {
        app.open_or_throw(graph);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "ibrflow-editor: %s\n", e.what());
        return 2;
      }
    } else {
      app.open(graph);
    }
  }
  std::optional<ScriptRunner> script;
  if (!script_file.empty()) {
    try {
      script.emplace(app, parse_script(read_file(script_file), script_file.string()), script_file.string());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ibrflow-editor: %s\n", e.what());
      return 1;
    }
  }
  LoopOptions lo;
  lo.width = width;
  lo.height = height;
  lo.frames = frames > 0 ? frames : (!screenshot.empty() && !script ? 4 : 0);
  lo.report_frame_time = report;
  if (!screenshot.empty()) lo.screenshot = screenshot;
  lo.script = script ? &*script : nullptr;
  lo.interactive = !batch;
  return run_window(app, lo);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrflow-editor: %s\n", e.what());
    return 1;
  }
}
