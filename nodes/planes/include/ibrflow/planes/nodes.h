// The plane node:
//   ibr.geometry.planes  scene, superpixels, depth_samples -> planes
#pragma once

#include "ibrflow/planes/plane_fit.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_planes_nodes(Registry& registry);

namespace planes {
// The node's params, each bound once to its PlaneParams field.
const ParamTable<PlaneParams>& param_table();
PlaneParams params_from_json(const json& params);
json stats_to_json(const PlaneStats& s);
}  // namespace planes

}  // namespace ibrflow
