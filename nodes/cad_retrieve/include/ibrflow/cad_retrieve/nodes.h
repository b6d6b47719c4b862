// CAD retrieval for multi-view objects:
//   ibr.cad.retrieve  detections (grouped) + scene + database -> poses (ranked models, no pose yet)
#pragma once

#include "ibrflow/cad_retrieve/retrieve.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_cad_retrieve_nodes(Registry& registry);

namespace cad_retrieve {
const ParamTable<RetrieveOptions>& param_table();
}

}  // namespace ibrflow
