// Registers a type id that the testnodes plugin also registers.
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("dup-type") {
  registry.add(ibrflow::NodeTypeBuilder("test.const", 1)
                   .output("out", ibrflow::DataType::Value, "")
                   .run([](ibrflow::NodeContext&) {})
                   .build());
}
