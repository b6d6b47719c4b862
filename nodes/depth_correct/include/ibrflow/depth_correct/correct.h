// Depth correction from the depth-error labels (thesis 5.2, "fix it"): the
// depth samples that lie on pixels labelled extra occluder (a surface that
// is not there) or missing occluder (the background's depth where a nearer
// surface is) are removed, so depth synthesis, run again after this,
// fills their superpixels from similar neighbours with depth, as it fills
// superpixels that never had any (Chaurasia et al. 2013). With a fill,
// the flagged pixels also get new samples at a better depth: the depth in
// front that the search of ibr.depth.errors found photo-consistent across
// the views (missing occluders), or the learned refinement's (both
// classes), one per label pixel.
#pragma once

#include <functional>

#include "ibrflow/data/features.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

namespace ibrflow::depth_correct {

enum class Fill { kNone, kSearch, kRefined };

struct CorrectOptions {
  bool drop_extra = true;    // samples on extra-occluder pixels
  bool drop_missing = true;  // samples on missing-occluder pixels
  Fill fill = Fill::kNone;
};

struct CorrectStats {
  long kept = 0, dropped_extra = 0, dropped_missing = 0;
  long passed = 0;  // synthetic samples, passed through unchecked
  long filled = 0;  // new samples on flagged pixels
  void add(const CorrectStats& o) {
    kept += o.kept, dropped_extra += o.dropped_extra, dropped_missing += o.dropped_missing, passed += o.passed,
        filled += o.filled;
  }
};

// `errors`: the view's label map (features kind depth_errors, label in
// channel 0) at any size; `camera`: the view at the samples' pixel size.
// Throws std::invalid_argument for an empty or channel-less label map.
data::DepthSampleView correct_samples(const data::DepthSampleView& samples, const data::FeatureView& errors,
                                      const data::Camera& camera, const CorrectOptions& o, CorrectStats* stats);

// The new samples of a fill: at the centre of every label pixel that
// `fill_on` accepts and where `depth` (CV_32F at the labels' size) is > 0,
// in the superpixel under it (`superpixels`: CV_32S at the camera's size;
// pixels outside every superpixel get none). Throws std::invalid_argument for
// maps of other sizes.
std::vector<data::DepthSample> fill_samples(const cv::Mat& labels, const cv::Mat& depth, const cv::Mat& superpixels,
                                            const std::function<bool(int label)>& fill_on);

}  // namespace ibrflow::depth_correct
