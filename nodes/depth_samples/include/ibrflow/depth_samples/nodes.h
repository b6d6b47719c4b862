// The depth-sample node of selective IBR:
//   ibr.depth.samples   scene, superpixels -> depth_samples   MVS points (with
//                       visibility) and optional mesh depth per superpixel
#pragma once

#include "ibrflow/depth_samples/depth_samples.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_depth_samples_nodes(Registry& registry);

namespace depth_samples {
// The node's params, each bound once to its DepthSampleParams field.
const ParamTable<DepthSampleParams>& param_table();
}  // namespace depth_samples

}  // namespace ibrflow
