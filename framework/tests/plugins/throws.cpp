// Fails while registering (e.g. a malformed descriptor).
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("throws") {
  registry.add(ibrflow::NodeTypeBuilder("Bad Id", 1).run([](ibrflow::NodeContext&) {}).build());
}
