// The synthetic scene family:
//   ibr.scene.synthetic  -> scene, heldout, truth   procedural street with ground truth
//   ibr.scene.district   -> scene, heldout, truth   the street repeated into blocks, streamed (scale tests)
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_scene_synthetic_nodes(Registry& registry);
void register_district_node(Registry& registry);

}  // namespace ibrflow
