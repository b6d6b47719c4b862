// Exposure that differs between the photos of one capture (thesis App. C),
// for ibr.scene.synthetic and ibr.scene.assets.
#pragma once

#include "ibrflow/param_table.h"

#include <cstdint>

namespace ibrflow::scene_synthetic {

// Per training view a gain exp(U(-gain, gain)) and per channel a white
// balance exp(U(-white_balance, white_balance)), drawn from `seed`, multiply
// its 8-bit values (a camera's gain on its encoded output; clipped at 255).
// Applied after MVS, so the geometry is the same with and without; held-out
// views keep the true colours, so scoring against them measures what the
// jitter costs. The factors go to train.extra.synthetic.exposure (per view:
// name, gain, rgb: the three products). Both 0: nothing changes.
struct ExposureJitter {
  double gain = 0;
  double white_balance = 0;
  std::uint32_t seed = 1;  // set by the node from its own seed
};

// exposure_jitter and white_balance_jitter, embedded by both scene nodes.
const ParamTable<ExposureJitter>& exposure_param_table();

}  // namespace ibrflow::scene_synthetic
