// Colour harmonization (thesis App. C): every image is mapped, per channel,
// into a median colour space built from the reconstructed points. A point
// seen by several views gets, per channel, the median of the colours the
// views show at its projections; each view's map M_i is fitted by robust
// (Huber-weighted, iteratively reweighted) least squares from the colours
// it shows to those medians, linear (y = a x, the thesis) or affine
// (y = a x + b). One round is the thesis' method; a point's median then
// carries the gains of the views that happen to see it, so views at the
// ends of a path get maps a few percent off. Each further round takes the
// medians of the colours harmonized so far and refits (the maps compose).
// A view with too few points, or whose fit is degenerate,
// keeps its colours and says why. The spread of the colours the views show
// of one point (mean absolute difference over pairs of views, 0-255
// levels, over channels) is measured before and after.
#pragma once

#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace ibrflow::color_harmonize {

struct HarmonizeOptions {
  bool enabled = true;    // false: the node passes the images through (and still measures the spread)
  bool affine = false;    // y = a x + b instead of y = a x
  int min_points = 30;    // points a view must see to be fitted
  double huber = 8.0;     // levels: residuals beyond are down-weighted (occlusions, specularities)
  int iterations = 10;    // reweighting rounds
  double max_gain = 4.0;  // a fitted gain outside [1/max_gain, max_gain] is refused as degenerate
  int window = 1;         // colours are the mean of the (2 window + 1)^2 pixels at a projection
  int rounds = 3;         // 1: the thesis; more: medians of the harmonized colours, refitted
  // The thesis' proposed extension (after Okura et al. 2015): after the
  // global map, a correction per superpixel, smoothed edge-aware.
  bool local = false;
  int local_min_points = 3;       // points a superpixel needs for its own correction
  double local_max_gain = 1.5;    // its gain is clamped to [1/x, x]
  double local_sigma_color = 12;  // levels: the joint bilateral filter's range
  double local_sigma_space = 0;   // px; 0: the superpixels' mean size
};

// What a point looks like from one view after the global map, and the
// point's median over the views (per channel, R, G, B): local_refine's data.
struct Residual {
  Eigen::Vector2d xy;
  std::array<double, 3> harmonized{}, target{};
};

struct ChannelMap {
  double gain = 1, offset = 0;
};

struct ViewMap {
  std::array<ChannelMap, 3> rgb;  // R, G, B
  int points = 0;                 // observations the fit used
  bool fitted = false;
  std::string note;  // why not fitted
};

struct Spread {
  double mean = 0, p95 = 0;  // over pairs of observations of one point, levels
  long pairs = 0;
  std::vector<double> per_view;  // mean over the pairs a view is in (-1: none)
};

struct HarmonizeResult {
  std::vector<ViewMap> maps;  // per camera
  Spread before, after;
  long points = 0;                               // points seen by 2 or more views inside their images
  std::vector<std::vector<Residual>> residuals;  // per camera, with `local` only
};

// `images`: BGR 8-bit, one per camera of `scene`, of its size. Throws
// std::invalid_argument for images that do not fit or options out of range.
HarmonizeResult harmonize(const data::Scene& scene, const std::vector<cv::Mat>& images, const HarmonizeOptions& o);

// The image through its map (rounded, clipped to 0-255).
cv::Mat apply_map(const cv::Mat& bgr, const ViewMap& m);

// The local correction of one harmonized view: per superpixel of `labels`
// (CV_32S, the image's size) with local_min_points residuals, the median
// log ratio target / harmonized per channel (clamped by local_max_gain);
// none elsewhere; the log gain image smoothed by a joint bilateral filter
// guided by the image, so the correction follows its edges, not the
// superpixels' borders. `corrected` counts the superpixels that had one.
cv::Mat local_refine(const cv::Mat& harmonized, const cv::Mat& labels, const std::vector<Residual>& residuals,
                     const HarmonizeOptions& o, int* corrected = nullptr);

// The multi-view colour difference of these images at the scene's points.
Spread measure_spread(const data::Scene& scene, const std::vector<cv::Mat>& images, int window);

}  // namespace ibrflow::color_harmonize
