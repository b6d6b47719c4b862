// Depth correction from the depth-error labels (thesis 5.2, "fix it"): the
// depth samples that lie on pixels labelled extra occluder (a surface that
// is not there) or missing occluder (the background's depth where a nearer
// surface is) are removed, so depth synthesis, run again after this,
// fills their superpixels from similar neighbours with depth, as it fills
// superpixels that never had any (Chaurasia et al. 2013).
#pragma once

#include "ibrflow/data/features.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

namespace ibrflow::depth_correct {

struct CorrectOptions {
  bool drop_extra = true;    // samples on extra-occluder pixels
  bool drop_missing = true;  // samples on missing-occluder pixels
};

struct CorrectStats {
  long kept = 0, dropped_extra = 0, dropped_missing = 0;
  long passed = 0;  // synthetic samples, passed through unchecked
  void add(const CorrectStats& o) {
    kept += o.kept, dropped_extra += o.dropped_extra, dropped_missing += o.dropped_missing, passed += o.passed;
  }
};

// `errors`: the view's label map (features kind depth_errors, label in
// channel 0) at any size; `camera`: the view at the samples' pixel size.
// Throws std::invalid_argument for an empty or channel-less label map.
data::DepthSampleView correct_samples(const data::DepthSampleView& samples, const data::FeatureView& errors,
                                      const data::Camera& camera, const CorrectOptions& o, CorrectStats* stats);

}  // namespace ibrflow::depth_correct
