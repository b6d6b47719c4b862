// libFuzzer target: any byte string given to the graph loader ends in a
// graph or a GraphParseError, and validation of a parsed graph never throws.
#include "ibrflow/graph.h"
#include "ibrflow/validate.h"

#include <cstdint>
#include <string>

namespace {
ibrflow::Registry& registry() {
  static ibrflow::Registry r = [] {
    ibrflow::Registry reg;
    auto run = [](ibrflow::NodeContext&) {};
    reg.add(ibrflow::NodeTypeBuilder("f.src", 1)
                .output("out", ibrflow::DataType::Value, "")
                .param_int("n", 1, 0, 10, "", "")
                .param_enum("mode", "a", {"a", "b"}, "")
                .param_vec("v", {0, 0, 0}, -1, 1, "", "")
                .run(run)
                .build());
    reg.add(ibrflow::NodeTypeBuilder("f.sink", 2)
                .input("in", ibrflow::DataType::Value, "")
                .multi_input("many", ibrflow::DataType::Value, "", false)
                .input("img", ibrflow::DataType::ImageSet, "", false)
                .output("out", ibrflow::DataType::Value, "")
                .param_float("x", 0.5, 0, 1, "", "")
                .param_path("p", "", "")
                .upgrade([](ibrflow::json& p, int) { p.erase("old"); })
                .run(run)
                .build());
    return reg;
  }();
  return r;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ibrflow::Graph g;
  try {
    g = ibrflow::parse_graph(text, "fuzz.json");
  } catch (const ibrflow::GraphParseError&) {
    return 0;
  }
  auto v = ibrflow::validate_graph(g, registry());
  (void)v.summary();
  (void)ibrflow::serialize_graph(g);
  if (v.ok()) {
    // A valid graph must survive a save/load round trip unchanged.
    const std::string once = ibrflow::serialize_graph(g);
    ibrflow::Graph again = ibrflow::parse_graph(once, "again.json");
    if (ibrflow::serialize_graph(again) != once) __builtin_trap();
    for (const auto& n : g.nodes) (void)ibrflow::resolve_params(g, n, *registry().find(n.type));
  }
  return 0;
}
