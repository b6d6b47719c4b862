// Where a view's depth is wrong (thesis 5.2): every pixel of every view
// gets one of four labels, from DAISY photo-consistency across the views
// that see its 3D point according to the depth itself:
//   0 reconstructed      its point's descriptors agree across the views (d low)
//   1 missing occluder   this view disagrees, the others agree among
//                        themselves (d high, d* low): something in front of
//                        the reconstructed surface is missing from the depth
//   2 extra occluder     no pair agrees (d and d* high): the depth holds a
//                        surface that is not there
//   3 no geometry        the pixel has no depth (forced)
// d (Eq. 5.2) is the cosine-weighted mean chi-square DAISY distance between
// this view and each view that sees the point; d* (Eq. 5.3) the same from
// a reference view to the others, this one excluded (the thesis takes the
// nearest view as the reference; here the best-agreeing one, since views
// near this one also see what it is missing). Both are mapped to [0, 1)
// (rho = 1 - exp(-d / consistency_tau)) before Eq. 5.5, and label 1 costs
// the larger of rho(d*) and 1 - rho(d), so it needs this view to disagree. The data term
// exp((rho - 1) / sigma) (Eq. 5.5-5.6) and Potts smoothness within a view
// (guide colours and depth, Eq. 5.7) and between each pixel and its point
// in its `multi_links` nearest views are minimised together by
// alpha-expansion over all views (one graph).
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/feature_daisy/daisy.h"

#include <opencv2/core.hpp>

#include <functional>
#include <vector>

namespace ibrflow::depth_errors {

enum ErrorLabel : int { kReconstructed = 0, kMissingOccluder = 1, kExtraOccluder = 2, kNoGeometry = 3 };
inline constexpr int kErrorLabels = 4;
const char* label_name(int label);

struct ErrorOptions {
  double sigma = 0.5;             // Eq. 5.5: photo-consistency threshold in (0, 1); also label 2's rho
  double consistency_tau = 0.05;  // rho = 1 - exp(-d / tau): the chi-square distance read as a mismatch in [0, 1)
  double lambda_single = 1.0;     // lambda_1: within a view (4-neighbours)
  double lambda_multi = 0;        // lambda_2: between views (off: it pulls a missing occluder towards the
                                  // background the other views rightly see at its point)
  double gamma_colour = 10;       // gamma_1, per squared guide-colour difference (channels in [0, 1])
  double gamma_depth = 100;       // gamma_2, per squared relative depth difference
  double depth_tolerance = 0.05;  // a view sees a point when its depth there is within this fraction
  int multi_links = 2;            // nearest views each pixel is linked to (thesis: 2)
  int max_cycles = 5;             // alpha-expansion cycles over the 4 labels
  // The search along the ray: where this view disagrees (rho(d) >= search_gate)
  // or no view sees the point, search_steps depths in front of the checked one
  // (inverse depth up to 1 + search_front times larger) and as many behind (up
  // to 1 - search_back times smaller) are scored against the search_views
  // nearest views, visibility unknown. A depth in front that this view agrees
  // on is direct evidence of a missing occluder (its depth is kept, so a
  // correction can use it), one behind of an extra occluder.
  int search_steps = 8;  // per side; 0: off (Eq. 5.5-5.6 as in the thesis)
  double search_front = 1.0;
  double search_back = 0.5;
  int search_views = 4;
  double search_gate = 0.2;
};

struct ErrorView {
  data::Camera camera;  // at the label maps' size, in the scene's frame
  cv::Mat depth;        // CV_32F, camera Z, 0 = no geometry
  cv::Mat guide;        // CV_32FC3, channels in [0, 1]: colour guiding the smoothness (superpixel means)
  const feature_daisy::DaisyLayers* daisy = nullptr;
  data::Camera daisy_camera;  // the camera at the DAISY layers' size
};

struct ErrorViewResult {
  cv::Mat labels;     // CV_8U, ErrorLabel
  cv::Mat d, d_star;  // CV_32F, Eq. 5.2 and 5.3 (d -1: not computed, no depth or no other view)
  cv::Mat seen_by;    // CV_8U, views (other than this one) that see the pixel's point
  // The search along the ray (-1: not searched): the best distance in front
  // and behind, and the depths (camera Z) where they were found.
  cv::Mat front, front_z, back, back_z;  // CV_32F
};

struct ErrorResult {
  std::vector<ErrorViewResult> views;
  double median_d = 0;  // over the pixels another view sees: how d compares with consistency_tau
  double energy_initial = 0, energy_final = 0;  // of the labelling by data terms alone, and after smoothing
  int cycles = 0;
  long nodes = 0, edges = 0;
};

// Throws std::invalid_argument for fewer than 2 views, maps that do not fit
// their cameras, missing or mismatched DAISY layers, or options out of range.
ErrorResult label_depth_errors(const std::vector<ErrorView>& views, const ErrorOptions& o,
                               const std::function<void()>& check_cancel = {});

}  // namespace ibrflow::depth_errors
