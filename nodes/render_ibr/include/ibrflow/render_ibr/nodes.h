// The IBR renderer nodes, one type per method from one builder:
//   ibr.render.fplan | plan | swarp | selective | ulr
//     scene, cameras, superpixels, depth_samples, planes [, labels] -> renders
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_render_ibr_nodes(Registry& registry);

}  // namespace ibrflow
