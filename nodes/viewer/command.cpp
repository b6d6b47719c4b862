// `ibrflow view` as a plugin command: arguments, plugin loading, then the
// window. The plugin loads its siblings (the folder it was loaded from) so
// the graph's node types are known without the CLI's registry.
#include "ibrflow/viewer/viewer.h"

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace ibrflow {
namespace {

constexpr const char* kUsage =
    "view GRAPH [--cache DIR] [--node ID] [--set NAME=VALUE]... [--method M] [--solver S]\n"
    "           [--view I] [--frames N] [--screenshot OUT.png] [--labels]";

std::filesystem::path this_plugin_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&this_plugin_dir), &info) && info.dli_fname)
    return std::filesystem::absolute(info.dli_fname).parent_path();
  return {};
}

int parse_int(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const int n = std::stoi(v, &used);
    if (used == v.size() && n >= 0) return n;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument(flag + " needs a non-negative integer, got '" + v + "'");
}

int view_command(const std::vector<std::string>& args) {
  viewer::SourceRequest req;
  viewer::ViewOptions opt;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      auto value = [&]() -> const std::string& {
        if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
        return args[++i];
      };
      if (a == "--cache") req.cache = value();
      else if (a == "--node") req.node = value();
      else if (a == "--set") req.sets.push_back(value());
      else if (a == "--method") opt.method = value();
      else if (a == "--solver") opt.solver = value();
      else if (a == "--view") opt.start_view = parse_int(a, value());
      else if (a == "--frames") opt.frames = parse_int(a, value());
      else if (a == "--screenshot") opt.screenshot = value();
      else if (a == "--labels") opt.labels = true;
      else if (a == "-h" || a == "--help") {
        std::printf("usage: ibrflow %s\n", kUsage);
        return 0;
      } else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option '" + a + "'");
      else if (req.graph.empty()) req.graph = a;
      else throw std::invalid_argument("unexpected argument '" + a + "'");
    }
    if (req.graph.empty()) throw std::invalid_argument("no GRAPH given");
    if (!opt.screenshot.empty() && opt.frames == 0)
      throw std::invalid_argument("--screenshot needs --frames N (a scripted run)");
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "ibrflow view: %s\nusage: ibrflow %s\n", e.what(), kUsage);
    return 1;
  }
  try {
    Registry reg;
    reg.load_plugins({this_plugin_dir()});
    const viewer::ViewSources src = viewer::resolve_sources(reg, req);
    if (!src.computed.empty())
      std::fprintf(stderr, "ibrflow view: computed %zu node(s) the cache did not hold\n",
                   src.computed.size());
    return viewer::run_viewer(src, opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ibrflow view: %s\n", e.what());
    return 1;
  }
}

}  // namespace

void register_viewer_command(Registry& registry) {
  CommandSpec c;
  c.name = "view";
  c.usage = kUsage;
  c.doc = "interactive selective-IBR viewer of a graph's render node (fly, snap to views, switch method)";
  c.run = view_command;
  registry.add_command(std::move(c));
}

}  // namespace ibrflow
