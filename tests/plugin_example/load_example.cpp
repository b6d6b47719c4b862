// Loads the out-of-tree example plugin built against the installed package and
// runs a 2-node graph of it: the check that the installed headers, library and
// CMake package are enough to write a working plugin.
//
//   load_example <path/to/example.so>
#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/registry.h"
#include "ibrflow/validate.h"

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace fs = std::filesystem;
using namespace ibrflow;

namespace {

int fail(const std::string& why) {
  std::cerr << "load_example: FAIL: " << why << "\n";
  return 1;
}

GraphNode scale_node(const std::string& id, json params) {
  GraphNode n;
  n.id = id;
  n.type = "example.scale";
  n.params = std::move(params);
  return n;
}

int check(const fs::path& plugin, const fs::path& tmp) {
  Registry reg;
  const PluginStatus& st = reg.load_plugin(plugin);
  if (st.state != PluginState::Loaded) return fail("'" + plugin.string() + "': " + st.error);
  if (st.name != "example") return fail("plugin is named '" + st.name + "', expected 'example'");
  const NodeType* t = reg.find("example.scale");
  if (!t) return fail("no node type example.scale after loading " + plugin.string());
  if (t->plugin != "example") return fail("example.scale is credited to '" + t->plugin + "'");

  Graph g;
  g.id = "example";
  g.base_dir = tmp;
  g.nodes = {scale_node("a", {{"value", 3.0}, {"factor", 2.0}}), scale_node("b", {{"factor", 10.0}})};
  g.links = {*parse_link("a.out -> b.in")};
  if (const auto v = validate_graph(g, reg); !v.ok()) return fail("graph invalid: " + v.summary());

  Cache cache(tmp / "cache");
  Executor ex(reg, cache);
  RunOptions opt;
  opt.jobs = 1;
  const RunResult r = ex.run(g, opt);
  for (const auto& n : r.nodes)
    if (n.state != NodeState::Done) return fail("node '" + n.node + "': " + n.error);
  const NodeStats* b = r.find("b");
  const json out = json::parse(read_file(b->outputs.at("out") / "value.json"));
  if (out.at("value").get<double>() != 60.0) return fail("b.out = " + out.dump() + ", expected 60");

  // A param out of its declared range is refused before anything runs.
  g.nodes[0].params["factor"] = 1e9;
  if (validate_graph(g, reg).ok()) return fail("factor = 1e9 passed validation");

  std::cout << "load_example: ok: " << plugin.string() << " (example.scale, 3 * 2 * 10 = 60)\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: load_example <path/to/example.so>\n";
    return 2;
  }
  const fs::path tmp = fs::temp_directory_path() / unique_name("ibrflow-load-example");
  fs::create_directories(tmp);
  int rc;
  try {
    rc = check(argv[1], tmp);
  } catch (const std::exception& e) {
    rc = fail(e.what());
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return rc;
}
