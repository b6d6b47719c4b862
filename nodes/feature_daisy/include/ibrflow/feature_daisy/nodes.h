// ibr.feature.daisy: dense DAISY layers per view of a scene (features,
// kind "daisy"), for the photo-consistency of ibr.depth.errors (thesis
// 5.2.1). Registered by plugins/depth.
#pragma once

#include "ibrflow/data/features.h"
#include "ibrflow/feature_daisy/daisy.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow::feature_daisy {

struct DaisyParams {
  DaisyOptions daisy;
  double scale = 0.5;  // views described at this fraction of their size (thesis: a quarter of 2400 px)
};
const ParamTable<DaisyParams>& param_table();

// The layers of a features artifact of kind "daisy" with their options;
// throws data::DataError naming the artifact for another kind or options
// that do not match the channels.
std::vector<DaisyLayers> layers_of(const data::FeatureSet& f);

void register_feature_daisy_nodes(Registry& registry);

}  // namespace ibrflow::feature_daisy
