// The depth the selective renderers use, as a map: per pixel, the plane of
// the superpixel under it (its median depth where no plane passed), 0 where
// the superpixel's depth came from synthesis only (the thesis' holes) or is
// missing (by default). What ibr.depth.errors checks, and what its scoring compares with
// the truth before and after correction.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

#include <opencv2/core.hpp>

namespace ibrflow::depth_errors {

// `full`: the view's camera (the superpixel labels' size); `small`: the
// map's camera. CV_32F camera Z, 0 = none. `with_synthesized`: synthesized
// superpixels keep their depth too (what the renderers draw after a
// correction emptied and re-synthesized them).
cv::Mat plane_depth(const data::Camera& full, const data::Camera& small, const cv::Mat& superpixel_labels,
                    const data::PlaneView& planes, bool with_synthesized = false);

}  // namespace ibrflow::depth_errors
