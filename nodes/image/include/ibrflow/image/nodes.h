// The image node family:
//   ibr.image.pattern      -> images       procedural street scene, no input files
//   ibr.image.blur         images -> images Gaussian blur
//   ibr.image.resize       images -> images scale factor or target width
//   ibr.eval.image_metrics images, reference -> metrics (PSNR, SSIM per image and mean)
#pragma once

#include "ibrflow/image/filters.h"
#include "ibrflow/image/pattern.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_image_nodes(Registry& registry);

namespace image {
// Each node's params, bound once to its options struct's fields.
const ParamTable<PatternSpec>& pattern_params();
const ParamTable<BlurOptions>& blur_params();
const ParamTable<ResizeOptions>& resize_params();
}  // namespace image

}  // namespace ibrflow
