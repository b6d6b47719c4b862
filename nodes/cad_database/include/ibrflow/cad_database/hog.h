// Histograms of oriented gradients on a cell grid (Dalal & Triggs 2005, in
// the per-cell layout of Felzenszwalb et al.'s DPM): every 8x8-pixel cell
// holds 9 unsigned orientation bins normalised by each of the 4 2x2-cell
// blocks around it (clipped at 0.2), 36 numbers. A window's descriptor is
// the cells under it, so one feature map per pyramid level serves every
// window and every linear filter (detection) and whole crops (retrieval).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ibrflow::cad_database {

inline constexpr int kHogBins = 9;
inline constexpr int kHogDims = 4 * kHogBins;  // per cell

struct HogMap {
  int rows = 0, cols = 0, cell = 8;  // cells
  std::vector<float> data;           // rows * cols * kHogDims, row-major
  const float* at(int r, int c) const { return data.data() + (static_cast<std::size_t>(r) * cols + c) * kHogDims; }
};

// Gradients by centred differences (the channel with the largest magnitude
// for colour images), votes interpolated bilinearly between the 4 nearest
// cells and the 2 nearest bins. Images smaller than one cell give an empty
// map. Accepts CV_8U with 1 or 3 channels.
HogMap hog(const cv::Mat& image, int cell = 8);

// The window of rows x cols cells at (r0, c0), flattened; cells outside the
// map are zero.
std::vector<float> hog_window(const HogMap& m, int r0, int c0, int rows, int cols);

// Scales v to unit length; a zero vector stays zero.
void normalise_l2(std::vector<float>& v);

}  // namespace ibrflow::cad_database
