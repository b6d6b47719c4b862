// Depth synthesis (Chaurasia et al. 2013; thesis §3.3.1):
// superpixels with too few depth samples ("targets") borrow a fronto-parallel
// depth from the superpixels with depth that are nearest in the image's
// superpixel graph, where an edge costs the colour-histogram distance of its
// two ends, so paths avoid crossing strong colour edges (often occlusion
// boundaries).
#pragma once

#include "ibrflow/data/superpixels.h"

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace ibrflow::depth_synthesis {

struct SynthesisParams {
  int min_samples = 3;          // real samples a superpixel needs at least to have depth
  double min_fraction = 0.005;  // ... and at least this share of its pixels
  int candidates = 40;          // most similar superpixels with depth kept per target
  int sources = 3;              // graph-nearest candidates the depth is taken from
  double max_chi2 = 2.0;        // histogram distance beyond which a superpixel is no candidate
  double max_path_cost = 10.0;  // graph distance beyond which a candidate is not reached
  double depth_ratio = 1.3;     // sources' depths spread more than this: nearest source only
  int samples_per_target = 15;  // synthetic samples written per filled target
  double synthetic_weight = 0.3;
  int passes = 2;          // later passes may use targets filled by earlier ones
  std::uint64_t seed = 1;  // sample positions
};

struct SynthesisStats {
  int superpixels = 0;
  int with_depth = 0;  // from real samples
  int filled = 0;      // targets given a synthetic depth
  int left = 0;        // targets left without depth
  std::size_t samples_added = 0;
  std::vector<int> filled_per_pass;
  void add(const SynthesisStats& o);
};

// Symmetric chi-squared distance Σ (h−g)² / (h+g+ε) of two histograms of the
// same length; stops summing (and returns a value > bound) once the partial
// sum exceeds `bound`, which is what makes scanning every superpixel cheap.
double chi2_distance(std::span<const float> h, std::span<const float> g,
                     double bound = std::numeric_limits<double>::infinity());

// One view. `samples` are that view's samples; the result holds its real
// samples unchanged and in order (earlier synthetic ones are dropped, so a
// second run gives the same result) followed by the synthetic samples, target
// by target. Needs the label image (sample positions lie inside the target).
// Throws std::invalid_argument for inconsistent input (ids, histogram sizes).
data::DepthSampleView synthesize_depth(const data::SuperpixelView& view, const data::DepthSampleView& samples,
                                       const SynthesisParams& p, SynthesisStats* stats = nullptr);

}  // namespace ibrflow::depth_synthesis
