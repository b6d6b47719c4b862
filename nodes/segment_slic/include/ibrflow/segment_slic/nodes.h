// The oversegmentation node of selective IBR:
//   ibr.segment.slic   scene -> superpixels   SLIC / SLICO / MSLIC per view, with
//                      adjacency, Lab histograms, mean colour, centroid and bbox
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/segment_slic/slic.h"

namespace ibrflow {

void register_segment_slic_nodes(Registry& registry);

namespace segment_slic {
// The node's params (max_megapixels aside), each bound once to its SlicParams field.
const ParamTable<SlicParams>& param_table();
}  // namespace segment_slic

}  // namespace ibrflow
