// ibr.depth.errors: per-pixel depth-error labels of every view (thesis
// 5.2), for the depth the selective renderers use (superpixel planes).
// Registered by plugins/depth.
#pragma once

#include "ibrflow/depth_errors/errors.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow::depth_errors {

struct ErrorParams {
  ErrorOptions errors;
  double downscale = 0.5;  // label maps at this fraction of the DAISY maps (thesis: a quarter of the photos)
};
const ParamTable<ErrorParams>& param_table();

void register_depth_errors_nodes(Registry& registry);

}  // namespace ibrflow::depth_errors
