// The depth-synthesis node:
//   ibr.depth.synthesis  scene, superpixels, depth_samples -> depth_samples
#pragma once

#include "ibrflow/depth_synthesis/synthesis.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_depth_synthesis_nodes(Registry& registry);

namespace depth_synthesis {
// The node's params, each bound once to its SynthesisParams field.
const ParamTable<SynthesisParams>& param_table();
// The params of a node run, checked and with defaults filled in.
SynthesisParams params_from_json(const json& params);
json stats_to_json(const SynthesisStats& s);
}  // namespace depth_synthesis

}  // namespace ibrflow
