#pragma once

#include "ibrflow/registry.h"

namespace ibrflow::scene_colmap {

// ibr.scene.colmap
void register_scene_colmap_nodes(Registry& r);

}  // namespace ibrflow::scene_colmap
