// The semi-convex hull node (thesis §4.4.5):
//   ibr.mesh.semiconvex  database (+ model) | mesh -> mesh   closed sphere-topology wrap of a CAD model
#pragma once

#include "ibrflow/mesh_semiconvex/hull.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_mesh_semiconvex_nodes(Registry& registry);

namespace mesh_semiconvex {
// Each SemiconvexOptions field bound once to its param, for every node that
// wraps a model (this one, the morph node).
const ParamTable<SemiconvexOptions>& semiconvex_param_table();
}  // namespace mesh_semiconvex

}  // namespace ibrflow
