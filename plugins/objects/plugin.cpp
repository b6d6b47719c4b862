// The objects plugin (objects.so): the car chain of thesis ch. 4 — CAD model
// database, detection, multi-view grouping, retrieval, initial pose,
// multi-view alignment, the semi-convex hull, the ARAP morph and their
// evaluation, and the mixed renderer that draws the substituted cars. One register_* call per node family.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_retrieve/nodes.h"
#include "ibrflow/detect_cars/nodes.h"
#include "ibrflow/detect_dnn/nodes.h"
#include "ibrflow/detect_multiview/nodes.h"
#include "ibrflow/eval_cars/nodes.h"
#include "ibrflow/eval_objects/nodes.h"
#include "ibrflow/mesh_morph/nodes.h"
#include "ibrflow/mesh_semiconvex/nodes.h"
#include "ibrflow/plugin.h"
#include "ibrflow/pose_align/nodes.h"
#include "ibrflow/pose_initial/nodes.h"
#include "ibrflow/render_mixed/nodes.h"

IBRFLOW_PLUGIN("objects") {
  ibrflow::register_cad_database_nodes(registry);
  ibrflow::register_detect_cars_nodes(registry);
  ibrflow::register_detect_multiview_nodes(registry);
  ibrflow::register_cad_retrieve_nodes(registry);
  ibrflow::register_pose_initial_nodes(registry);
  ibrflow::register_pose_align_nodes(registry);
  ibrflow::register_detect_dnn_nodes(registry);
  ibrflow::register_eval_objects_nodes(registry);
  ibrflow::register_eval_cars_nodes(registry);
  ibrflow::register_mesh_semiconvex_nodes(registry);
  ibrflow::register_mesh_morph_nodes(registry);
  ibrflow::register_render_mixed_nodes(registry);
}
