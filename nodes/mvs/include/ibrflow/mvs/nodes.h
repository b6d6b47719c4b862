// Dense depth from photos on the CPU:
//   ibr.mvs.patchmatch  scene -> depth_maps (per view depth, normal, cost)
//   ibr.mvs.fuse        scene, depth_maps -> scene (its points the fused dense ones)
#pragma once

#include "ibrflow/mvs/fuse.h"
#include "ibrflow/mvs/patchmatch.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_mvs_nodes(Registry& registry);

namespace mvs {

struct PatchMatchParams {
  PatchMatchOptions match;
  double scale = 0.5;                   // views matched at this fraction of their size
  int sources = 4;                      // neighbour views per reference
  double min_angle_deg = 1.0;           // shared points seen at a smaller triangulation angle do not count
  int geometric_iterations = 2;         // sweeps of the geometric-consistency pass; 0: photometric only
  double min_depth = 0, max_depth = 0;  // both > 0: this range for every view; else each view's sparse points'
};

const ParamTable<PatchMatchParams>& patchmatch_param_table();
const ParamTable<FuseOptions>& fuse_param_table();

}  // namespace mvs
}  // namespace ibrflow
