// Reading ibr.mvs.patchmatch's output back (not installed): for the fusion
// and the depth evaluation.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/mvs/fuse.h"

#include <vector>

namespace ibrflow::mvs {

// The maps (depth, world normal, cost), each matched by name to `cameras`
// (MapView::view is the index there); NodeError naming input 'depth_maps'
// on bad data or a view the cameras lack.
std::vector<MapView> read_maps(const Artifact& depth_maps, const std::vector<data::Camera>& cameras);

}  // namespace ibrflow::mvs
