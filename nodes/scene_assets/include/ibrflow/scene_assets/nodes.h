// Scenes with ground truth from asset files:
//   ibr.scene.assets  -> scene, heldout, truth   a textured scene mesh + car meshes
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_scene_assets_nodes(Registry& registry);

}  // namespace ibrflow
