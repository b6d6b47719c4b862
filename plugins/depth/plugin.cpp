// The depth plugin (depth.so): depth-error detection and correction
// (thesis chapter 5). One register_* call per node family.
#include "ibrflow/depth_correct/nodes.h"
#include "ibrflow/depth_errors/evaluate.h"
#include "ibrflow/depth_errors/nodes.h"
#include "ibrflow/depth_learn/nodes.h"
#include "ibrflow/feature_daisy/nodes.h"
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("depth") {
  ibrflow::feature_daisy::register_feature_daisy_nodes(registry);
  ibrflow::depth_errors::register_depth_errors_nodes(registry);
  ibrflow::depth_errors::register_depth_errors_eval_node(registry);
  ibrflow::depth_errors::register_plane_depth_eval_node(registry);
  ibrflow::depth_correct::register_depth_correct_nodes(registry);
  ibrflow::depth_learn::register_depth_learn_nodes(registry);
}
