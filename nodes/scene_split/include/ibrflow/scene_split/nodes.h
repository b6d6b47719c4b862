// The split node:
//   ibr.scene.split  scene -> training, heldout
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_scene_split_nodes(Registry& registry);

}  // namespace ibrflow
