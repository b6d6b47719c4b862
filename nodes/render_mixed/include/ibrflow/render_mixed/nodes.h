// The mixed renderer of object substitution (thesis §4.5):
//   ibr.render.mixed  scene, cameras, superpixels, depth_samples, planes, labels, poses [, database] -> renders
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/render_mixed/mixed.h"

#include <string>

namespace ibrflow {

void register_render_mixed_nodes(Registry& registry);

namespace render_mixed {

enum class CarPass {
  Ulr,        // the car drawn by ULR on its mesh over the background without it
  Selective,  // no substitution: the car's superpixels by selective IBR like the rest
};

struct MixedParams {
  render_ibr::NodeParams background;  // ibr.render.selective's params, named as there
  CarPass car = CarPass::Ulr;
  CarMesh car_mesh = CarMesh::Morphed;
  int car_views = 4;       // source views ULR blends per car pixel
  double car_cover = 0.3;  // share of a source superpixel on a car that drops it
  int car_margin_px = 3;   // the cars' masks in the sources grow by this
  std::string name;        // the run's name in renders.json and the report; empty: by car and car_mesh
};

const ParamTable<MixedParams>& param_table();
// "Mixed", "Mixed_aligned", "Mixed_initial", "Selective" unless `name` is set.
std::string run_name(const MixedParams& p);

}  // namespace render_mixed
}  // namespace ibrflow
