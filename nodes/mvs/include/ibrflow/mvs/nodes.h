// Dense depth from photos on the CPU:
//   ibr.mvs.patchmatch  scene -> depth_maps (per view depth, normal, cost)
//   ibr.mvs.fuse        scene, depth_maps -> scene (its points the fused dense ones)
//   ibr.eval.depth      depth_maps, truth -> metrics (completeness and accuracy per material)
#pragma once

#include "ibrflow/data/truth.h"
#include "ibrflow/mvs/fuse.h"
#include "ibrflow/mvs/patchmatch.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <map>
#include <string>
#include <vector>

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

struct DepthEvalOptions {
  double max_cost = 0.5;  // a pixel has depth when its cost is at most this
};
const ParamTable<DepthEvalOptions>& depth_eval_param_table();

struct DepthCounts {
  long pixels = 0, with_depth = 0, within_1pct = 0, within_5pct = 0;
};
struct DepthScore {
  std::map<std::string, DepthCounts> by_material;  // material name (truth's table), and "all"
};
// Every map pixel over a true surface (truth depth > 0), at the truth pixel
// under its centre, counted per material.
DepthScore score_depth(const std::vector<MapView>& maps, const data::Truth& truth, const DepthEvalOptions& o);
void register_depth_eval_node(Registry& registry);

}  // namespace mvs
}  // namespace ibrflow
