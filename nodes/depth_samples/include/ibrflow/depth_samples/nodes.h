// The depth-sample node of selective IBR:
//   ibr.depth.samples   scene, superpixels -> depth_samples   MVS points (with
//                       visibility) and optional mesh depth per superpixel
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_depth_samples_nodes(Registry& registry);

}  // namespace ibrflow
