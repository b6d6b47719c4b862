// A second good plugin, apart from testnodes: one node type and one command,
// so a command that needs only one of the two can be seen to open only it.
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("other-types") {
  registry.add(ibrflow::NodeTypeBuilder("test.other", 1)
                   .output("out", ibrflow::DataType::Value, "")
                   .run([](ibrflow::NodeContext&) {})
                   .build());
  registry.add_command(
      {"other", "", "a command of the second plugin", [](const std::vector<std::string>&) { return 0; }, ""});
}
