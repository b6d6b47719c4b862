// SLIC oversegmentation of one view (thesis §3.2; Achanta et al. 2012) and the
// per-superpixel features depth synthesis and labelling need: pixel count,
// centroid, bounding box, mean Lab colour, 1-D Lab histograms and the
// 4-neighbour adjacency graph.
#pragma once

#include "ibrflow/data/superpixels.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace ibrflow::segment_slic {

enum class SlicAlgorithm { Slic, Slico, Mslic };
std::optional<SlicAlgorithm> slic_algorithm_from_string(std::string_view s);
std::string_view to_string(SlicAlgorithm a);

struct SlicParams {
  SlicAlgorithm algorithm = SlicAlgorithm::Slico;
  bool by_size = false;  // true: region_size is the knob, else count
  int count = 1500;      // target superpixels per image
  int region_size = 25;  // grid step S in px
  double ruler = 10;     // compactness m (SLIC, MSLIC; SLICO adapts it)
  int iterations = 10;
  int min_size_percent = 25;  // enforceLabelConnectivity, % of the mean superpixel size
  bool blur = true;           // 3x3 Gaussian before segmenting, as OpenCV's header advises
  int hist_bins = 20;         // per Lab channel
};

// The grid step SLIC gets for an image of `size`: from count or region_size,
// clamped to [1, min(width, height)] (OpenCV crashes on a step larger than
// the image). 1 means one superpixel per pixel.
int slic_region_size(cv::Size size, const SlicParams& p);

// Segments an 8-bit BGR (or grey) image. Labels come back contiguous
// 0..K-1 in raster order of first appearance, so the result is deterministic.
data::SuperpixelView segment(const cv::Mat& bgr, const SlicParams& p);

// Features of a given label map (CV_32S, ids 0..K-1) over an 8-bit BGR image.
data::SuperpixelView superpixel_features(const cv::Mat& bgr, const cv::Mat& labels, int count, int hist_bins);

// Maps arbitrary non-negative labels to 0..K-1 in raster order; returns K.
int compact_labels(cv::Mat& labels);

// The image with superpixel borders drawn (a pixel whose right or lower
// neighbour has another label), for inspection.
cv::Mat boundary_overlay(const cv::Mat& bgr, const cv::Mat& labels);

}  // namespace ibrflow::segment_slic
