#include "ibrflow/plugin.h"
#include "testnodes.h"

IBRFLOW_PLUGIN("testnodes") { ibrflow::testnodes::register_all(registry); }
