// ibr.color.harmonize (thesis App. C): a scene whose images are mapped into
// the median colour space of its reconstructed points.
#pragma once

#include "ibrflow/color_harmonize/harmonize.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow::color_harmonize {

const ParamTable<HarmonizeOptions>& param_table();
void register_color_harmonize_nodes(Registry& registry);

}  // namespace ibrflow::color_harmonize
