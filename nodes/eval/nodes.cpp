#include "ibrflow/eval/nodes.h"

namespace ibrflow {

void register_eval_nodes(Registry& registry) {
  registry.add(eval::metrics_node());
  registry.add(eval::report_node());
  registry.add(eval::seeds_node());
}

}  // namespace ibrflow
