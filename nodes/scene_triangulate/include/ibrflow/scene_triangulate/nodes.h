// ibr.scene.triangulate: sparse points for a scene whose cameras are known
// but which has none (NeRF / Instant-NGP transforms.json, rigs), so the
// nodes that need points (depth samples, stereo ranges) can run on it.
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/scene_triangulate/triangulate.h"

#include <string>

namespace ibrflow::scene_triangulate {

struct TriangulateParams {
  TriangulateOptions tri;
  std::string when = "no_points";  // "no_points": pass a scene with points through; "always"
};
// Each param bound once to its field.
const ParamTable<TriangulateParams>& param_table();

void register_scene_triangulate_nodes(Registry& registry);

}  // namespace ibrflow::scene_triangulate
