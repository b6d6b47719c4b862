// Dense DAISY descriptors (Tola, Lepetit & Fua 2010), written here because
// Debian's OpenCV ships no xfeatures2d. The image's gradient is split into
// `orientations` half-rectified directional derivatives; each is blurred
// by Gaussians of growing sigma, one layer per ring. A descriptor samples
// a histogram (one value per orientation) at its centre from the first
// layer and at `ring_points` points on each ring of radius
// radius * (q + 1) / rings from layer q: (1 + rings * ring_points)
// histograms, 200 values at the defaults (R 15, Q 3, T 8, H 8), each
// histogram normalised to sum 1. Only the layers are stored; descriptors
// are sampled from them where they are needed (bilinear), so a dense map
// costs rings * orientations floats per pixel instead of 200.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ibrflow::feature_daisy {

struct DaisyOptions {
  double radius = 15;    // px of the image given: the outer ring's radius
  int rings = 3;         // Q
  int ring_points = 8;   // T, histograms per ring
  int orientations = 8;  // H, bins per histogram
};

// The blurred orientation layers of one image: layers[q] is CV_32FC(H), the
// histogram of ring q (and of the centre, for q = 0) at every pixel.
struct DaisyLayers {
  DaisyOptions options;
  std::vector<cv::Mat> layers;
  int width() const { return layers.empty() ? 0 : layers[0].cols; }
  int height() const { return layers.empty() ? 0 : layers[0].rows; }
};

// Throws std::invalid_argument for an empty or non-CV_32F/CV_8U image or
// options out of range (radius <= 0, rings < 1, ring_points < 1,
// orientations < 2 or > 64). 8-bit images are scaled to [0, 1]; colour is
// converted to grey.
DaisyLayers compute_layers(const cv::Mat& image, const DaisyOptions& o);

int descriptor_size(const DaisyOptions& o);
int histogram_count(const DaisyOptions& o);

// The descriptor centred at (x, y), in the image's pixel indices (pixel i
// at i, so a scene's continuous coordinate u is u - 0.5), with the grid
// rotated by `rotation_bins` orientation bins (360 / H degrees each, image
// x towards image y) and the histograms' bins shifted with it, so a
// rotated image gives the same descriptor at the rotated point. Samples
// off the image take the nearest border pixel. `out` holds
// descriptor_size() floats.
void descriptor(const DaisyLayers& d, double x, double y, int rotation_bins, float* out);

// Mean over the histograms of the chi-square distance
// 0.5 * sum (a - b)^2 / (a + b): 0 for equal descriptors, at most 1.
double chi2_distance(const float* a, const float* b, const DaisyOptions& o);

}  // namespace ibrflow::feature_daisy
