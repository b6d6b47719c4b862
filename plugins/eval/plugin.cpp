// The evaluation plugin (eval.so): render metrics against held-out photos
// and ground truth, and the benchmark report.
#include "ibrflow/eval/nodes.h"
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("eval") { ibrflow::register_eval_nodes(registry); }
