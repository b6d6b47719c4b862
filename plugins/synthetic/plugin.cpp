// The synthetic plugin (synthetic.so): scenes with ground truth, rendered headless.
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow/plugin.h"
#include "ibrflow/scene_synthetic/nodes.h"

IBRFLOW_PLUGIN("synthetic") {
  ibrflow::register_scene_synthetic_nodes(registry);
  ibrflow::register_scene_assets_nodes(registry);
}
