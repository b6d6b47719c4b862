// The oversegmentation node of selective IBR:
//   ibr.segment.slic   scene -> superpixels   SLIC / SLICO / MSLIC per view, with
//                      adjacency, Lab histograms, mean colour, centroid and bbox
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_segment_slic_nodes(Registry& registry);

}  // namespace ibrflow
