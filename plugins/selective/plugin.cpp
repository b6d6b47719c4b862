// The selective-IBR plugin (selective.so), thesis chapter 3: one register
// call per node family, in pipeline order; add new families here. Headless:
// the `ibrflow view` window is view.so's.
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/floor/nodes.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/plugin.h"
#include "ibrflow/render_ibr/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/select_bayes/nodes.h"

IBRFLOW_PLUGIN("selective") {
  ibrflow::register_segment_slic_nodes(registry);
  ibrflow::register_depth_samples_nodes(registry);
  ibrflow::floor::register_floor_nodes(registry);
  ibrflow::register_depth_synthesis_nodes(registry);
  ibrflow::register_planes_nodes(registry);
  ibrflow::register_select_bayes_nodes(registry);
  ibrflow::register_render_ibr_nodes(registry);
}
