// The objects plugin (objects.so): the car chain of thesis ch. 4 — CAD model
// database, detection, multi-view grouping, retrieval, initial pose and
// their evaluation. One register_* call per node family.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("objects") { ibrflow::register_cad_database_nodes(registry); }
