// The depth-error labels against a synthetic scene's truth (thesis ch. 5
// had none to score them on). Each label pixel's true class comes from its
// checked depth z and the true depth t at its centre:
//   no geometry      z = 0
//   reconstructed    |z - t| <= tolerance * t
//   missing occluder z > t (1 + tolerance): a true surface in front of the
//                    depth is missing from it
//   extra occluder   z < t (1 - tolerance), or t = 0 (sky): the depth holds a
//                    surface in front of the true one, or where none is
#pragma once

#include "ibrflow/data/features.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/depth_errors/errors.h"
#include "ibrflow/registry.h"

#include <array>

namespace ibrflow::depth_errors {

struct DepthErrorStats {
  long pixels = 0;
  double median_rel = 0;                    // median |z - t| / t
  double within_1pct = 0, within_5pct = 0;  // shares
};

struct ErrorScore {
  // confusion[true][predicted], pixels of the training views the truth has.
  std::array<std::array<long, kErrorLabels>, kErrorLabels> confusion{};
  std::array<double, kErrorLabels> precision{}, recall{};  // -1 where undefined (no such pixel)
  DepthErrorStats all, flagged;  // the checked depth where it and the truth exist; flagged: labelled 1 or 2
  int views = 0;
};

// The truth (CV_32F, any size) under the centre of pixel (x, y) of a
// width x height map: how every score here, and the learned refinement's
// targets, sample it.
float truth_at(const cv::Mat& truth, int x, int y, int width, int height);
int true_class(float depth, float truth, double tolerance);

// `errors`: features of kind depth_errors (ibr.depth.errors). Views the
// truth lacks are skipped. Throws data::DataError for another kind.
ErrorScore score_errors(const data::FeatureSet& errors, const data::Truth& truth, double tolerance);

void register_depth_errors_eval_node(Registry& registry);
// ibr.eval.plane_depth (plane_depth_eval.cpp).
void register_plane_depth_eval_node(Registry& registry);

}  // namespace ibrflow::depth_errors
