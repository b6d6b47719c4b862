// The plane node:
//   ibr.geometry.planes  scene, superpixels, depth_samples -> planes
#pragma once

#include "ibrflow/planes/plane_fit.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_planes_nodes(Registry& registry);

namespace planes {
PlaneParams params_from_json(const json& params);
json stats_to_json(const PlaneStats& s);
}  // namespace planes

}  // namespace ibrflow
