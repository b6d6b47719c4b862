// Small pieces the per-superpixel preprocessing nodes (depth synthesis,
// planes) share: pixels grouped by superpixel, samples grouped by superpixel,
// a weighted median and a seeded generator whose output is the same on every
// platform (std:: distributions are not).
#pragma once

#include "ibrflow/data/superpixels.h"

#include <cstdint>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace ibrflow::depth_synthesis {

// Pixels of every superpixel, row-major within each, from a CV_32S label
// image (one counting sort, O(pixels)).
class PixelIndex {
 public:
  PixelIndex() = default;
  // Throws std::invalid_argument when a label is outside [0, count).
  PixelIndex(const cv::Mat& labels, int count);
  // Linear indices y * width + x.
  std::span<const int> pixels(int superpixel) const {
    return {order_.data() + start_[superpixel], static_cast<std::size_t>(start_[superpixel + 1] - start_[superpixel])};
  }
  int width() const { return width_; }
  int height() const { return height_; }
  bool empty() const { return order_.empty(); }

 private:
  int width_ = 0, height_ = 0;
  std::vector<int> start_;  // count + 1 offsets into order_
  std::vector<int> order_;
};

// A sample a node can use: finite position and weight > 0, depth > 0.
bool usable(const data::DepthSample& s);

// Indices into `samples` of each superpixel's usable samples, in input order.
// Throws std::invalid_argument naming the sample whose superpixel id is out
// of range (ids refer to the segmentation the samples were made with).
std::vector<std::vector<int>> samples_by_superpixel(const data::DepthSampleView& samples, int count);

// The smallest value whose cumulative weight reaches half the total; with
// equal weights the lower median. 0 for an empty set. Reorders `values`.
double weighted_median(std::vector<std::pair<double, double>>& values /* value, weight */);

// SplitMix64 (Steele et al. 2014): tiny, fast and fully specified, so a seed
// gives the same samples on every compiler.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n), n > 0; the modulo bias (< n / 2^64) is irrelevant for
  // the small n used here.
  std::uint64_t below(std::uint64_t n) { return next() % n; }

 private:
  std::uint64_t s_;
};

// A seed per (user seed, view name, item), so a view's result does not depend
// on which other views are in the set or on their order.
std::uint64_t item_seed(std::uint64_t seed, std::string_view view, std::uint64_t item);

}  // namespace ibrflow::depth_synthesis
