// ibr.depth.correct: depth samples without those the depth-error labels
// flag, for depth synthesis to fill again. Registered by plugins/depth.
#pragma once

#include "ibrflow/depth_correct/correct.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow::depth_correct {

const ParamTable<CorrectOptions>& param_table();
void register_depth_correct_nodes(Registry& registry);

}  // namespace ibrflow::depth_correct
