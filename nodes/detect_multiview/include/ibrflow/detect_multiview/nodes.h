// Per-view boxes to multi-view objects:
//   ibr.detect.multiview  detections + scene -> detections (with objects)
#pragma once

#include "ibrflow/detect_multiview/group.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_detect_multiview_nodes(Registry& registry);

namespace detect_multiview {
const ParamTable<GroupOptions>& param_table();
}

}  // namespace ibrflow
