// `ibrflow view` (view.so): arguments, plugins, the node's view, the window.
// The module loads the plugins beside it (the folder it was loaded from), so
// the graph's node types and their views are known without the CLI's registry.
#include "window.h"

#include "ibrflow/plugin.h"
#include "ibrflow/view/controller.h"

#include <dlfcn.h>

#include <cstdio>
#include <stdexcept>
#include <string>

namespace ibrflow::view {
namespace {

constexpr const char* kUsage =
    "view GRAPH [--cache DIR] [--node ID] [--set NAME=VALUE]... [--mode M] [--switch NAME[=on|off]]...\n"
    "           [--view I] [--frames N] [--screenshot OUT.png] [--record-path PATH.json]";

std::filesystem::path this_module_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&this_module_dir), &info) && info.dli_fname)
    return std::filesystem::absolute(info.dli_fname).parent_path();
  return {};
}

int parse_count(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const int n = std::stoi(v, &used);
    if (used == v.size() && n >= 0) return n;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument(flag + " needs a non-negative integer, got '" + v + "'");
}

// Where K's keyframes go unless --record-path says: next to the graph.
std::filesystem::path default_path_file(const std::filesystem::path& graph) {
  std::filesystem::path p = graph;
  p.replace_extension(".path.json");
  return p;
}

int view_command(const std::vector<std::string>& args) {
  SourceRequest req;
  WindowOptions opt;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      auto value = [&]() -> const std::string& {
        if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
        return args[++i];
      };
      if (a == "--cache")
        req.cache = value();
      else if (a == "--node")
        req.node = value();
      else if (a == "--set")
        req.sets.push_back(value());
      else if (a == "--mode")
        opt.mode = value();
      else if (a == "--switch")
        opt.switches.push_back(value());
      else if (a == "--view")
        opt.start_view = parse_count(a, value());
      else if (a == "--frames")
        opt.frames = parse_count(a, value());
      else if (a == "--screenshot")
        opt.screenshot = value();
      else if (a == "--record-path")
        opt.record_path = value();
      else if (a == "-h" || a == "--help") {
        std::printf("usage: ibrflow %s\n\n%s\n", kUsage, key_help().c_str());
        return 0;
      } else if (!a.empty() && a[0] == '-')
        throw std::invalid_argument("unknown option '" + a + "'");
      else if (req.graph.empty())
        req.graph = a;
      else
        throw std::invalid_argument("unexpected argument '" + a + "'");
    }
    if (req.graph.empty()) throw std::invalid_argument("no GRAPH given");
    if (!opt.screenshot.empty() && opt.frames == 0)
      throw std::invalid_argument("--screenshot needs --frames N (a scripted run)");
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "ibrflow view: %s\nusage: ibrflow %s\n", e.what(), kUsage);
    return 1;
  }
  if (opt.record_path.empty()) opt.record_path = default_path_file(req.graph);
  try {
    Registry reg;
    reg.load_plugins({this_module_dir()});
    const ViewSources src = resolve_sources(reg, req);
    if (!src.computed.empty())
      std::fprintf(stderr, "ibrflow view: computed %zu node(s) the cache did not hold\n", src.computed.size());
    return run_window(src, reg.find(src.request.type)->view(src.request), opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrflow view: %s\n", e.what());
    return 1;
  }
}

}  // namespace
}  // namespace ibrflow::view

IBRFLOW_PLUGIN("view") {
  ibrflow::CommandSpec c;
  c.name = "view";
  c.usage = ibrflow::view::kUsage;
  c.doc =
      "interactive view of a graph's node (any node type with a view): fly, snap to its input views, "
      "switch modes, record a camera path";
  c.run = ibrflow::view::view_command;
  registry.add_command(std::move(c));
}
