// The synthetic scene family:
//   ibr.scene.synthetic  -> scene, heldout, truth   procedural street with ground truth
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_scene_synthetic_nodes(Registry& registry);

}  // namespace ibrflow
