// `ibrflow validate`, and the graph loading that `run` shares with it.
#include "cli.h"

#include "ibrflow/fsutil.h"

#include <iostream>

namespace ibrflow::cli {
namespace {

const char* level_name(Diagnostic::Level l) { return l == Diagnostic::Level::Error ? "error" : "warning"; }

}  // namespace

LoadedGraph load_graph(const Registry& reg, const fs::path& file, const std::vector<std::string>& sets) {
  // load_graph_file reports an unreadable file as a parse error; checking
  // first keeps "cannot read" (exit 1) apart from "not a graph" (exit 2).
  // Checked without opening: a FIFO would block, /dev/zero would never end.
  if (const std::string why = regular_file_problem(file, kMaxGraphFileBytes); !why.empty())
    throw CliError(kUsage, "cannot read graph file '" + file.string() + "': " + why);

  LoadedGraph out;
  try {
    out.graph = load_graph_file(file);
  } catch (const GraphParseError& e) {
    out.diagnostics.push_back({Diagnostic::Level::Error, "", e.what()});
    return out;
  }
  for (const auto& s : sets) {
    try {
      apply_override(out.graph, reg, s);
    } catch (const std::invalid_argument& e) {
      throw CliError(kUsage, file.string() + ": " + e.what());
    }
  }
  Validation v = validate_graph(out.graph, reg);
  out.ok = v.ok();
  out.diagnostics = std::move(v.diagnostics);
  return out;
}

void print_diagnostics(const fs::path& file, const std::vector<Diagnostic>& diags) {
  for (const auto& d : diags) {
    // A parse error already starts with the file name.
    if (d.level == Diagnostic::Level::Error && d.node.empty() && d.message.rfind(file.string(), 0) == 0) {
      std::cerr << d.message << "\n";
      continue;
    }
    std::cerr << file.string() << ": " << level_name(d.level) << ": "
              << (d.node.empty() ? "" : "node '" + d.node + "': ") << d.message << "\n";
  }
}

json diagnostics_json(const std::vector<Diagnostic>& diags) {
  json out = json::array();
  for (const auto& d : diags) out.push_back({{"level", level_name(d.level)}, {"node", d.node}, {"message", d.message}});
  return out;
}

void print_json_failure(const CliError& e) {
  std::cout << json{{"ok", false}, {"exit", e.code}, {"error", e.what()}, {"diagnostics", e.diagnostics}}.dump(2)
            << "\n"
            << std::flush;
}

int cmd_validate(const Registry& reg, const ValidateOptions& opt) {
  const LoadedGraph lg = load_graph(reg, opt.graph, opt.sets);
  if (opt.json) {
    std::cout << json{{"file", opt.graph.string()},
                      {"graph", lg.graph.id},
                      {"ok", lg.ok},
                      {"diagnostics", diagnostics_json(lg.diagnostics)}}
                     .dump(2)
              << "\n";
  } else {
    print_diagnostics(opt.graph, lg.diagnostics);
    if (lg.ok)
      std::cerr << opt.graph.string() << ": valid (" << lg.graph.nodes.size() << " nodes, " << lg.graph.links.size()
                << " links)\n";
  }
  return lg.ok ? kOk : kInvalid;
}

}  // namespace ibrflow::cli
