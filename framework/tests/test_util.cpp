#include "test_util.h"

#include "ibrflow/fsutil.h"
#include "testnodes.h"

namespace ibrflow::test {

Registry test_registry() {
  Registry r;
  testnodes::register_all(r);
  return r;
}

Graph graph_from(const std::string& text, const std::filesystem::path& base) {
  Graph g = parse_graph(text, "test.json");
  g.base_dir = base;
  return g;
}

}  // namespace ibrflow::test
