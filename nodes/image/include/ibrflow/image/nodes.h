// The image node family:
//   ibr.image.pattern      -> images       procedural street scene, no input files
//   ibr.image.blur         images -> images Gaussian blur
//   ibr.image.resize       images -> images scale factor or target width
//   ibr.eval.image_metrics images, reference -> metrics (PSNR, SSIM per image and mean)
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_image_nodes(Registry& registry);

}  // namespace ibrflow
