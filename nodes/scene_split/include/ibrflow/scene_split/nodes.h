// The split node:
//   ibr.scene.split  scene -> training, heldout
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/scene_split/split.h"

namespace ibrflow {

void register_scene_split_nodes(Registry& registry);

namespace scene_split {
// The node's params, each bound once to its SplitOptions field.
const ParamTable<SplitOptions>& param_table();
}  // namespace scene_split

}  // namespace ibrflow
