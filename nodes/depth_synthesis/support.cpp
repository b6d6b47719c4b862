#include "ibrflow/depth_synthesis/support.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::depth_synthesis {

PixelIndex::PixelIndex(const cv::Mat& labels, int count) : width_(labels.cols), height_(labels.rows) {
  if (count < 0) throw std::invalid_argument("negative superpixel count");
  if (labels.empty()) {
    start_.assign(static_cast<std::size_t>(count) + 1, 0);
    return;
  }
  if (labels.type() != CV_32S) throw std::invalid_argument("label image is not int32");
  start_.assign(static_cast<std::size_t>(count) + 1, 0);
  for (int y = 0; y < height_; ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = 0; x < width_; ++x) {
      const int l = row[x];
      if (l < 0 || l >= count)
        throw std::invalid_argument("label " + std::to_string(l) + " at pixel (" + std::to_string(x) + ", " +
                                    std::to_string(y) + ") is outside 0.." + std::to_string(count - 1));
      ++start_[static_cast<std::size_t>(l) + 1];
    }
  }
  for (std::size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
  order_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (int y = 0; y < height_; ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = 0; x < width_; ++x) order_[static_cast<std::size_t>(fill[row[x]]++)] = y * width_ + x;
  }
}

bool usable(const data::DepthSample& s) {
  return std::isfinite(s.xy.x()) && std::isfinite(s.xy.y()) && std::isfinite(s.depth) && s.depth > 0 &&
         std::isfinite(s.weight) && s.weight > 0;
}

std::vector<std::vector<int>> samples_by_superpixel(const data::DepthSampleView& samples, int count) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(std::max(count, 0)));
  for (std::size_t i = 0; i < samples.samples.size(); ++i) {
    const auto& s = samples.samples[i];
    if (s.superpixel < 0 || s.superpixel >= count)
      throw std::invalid_argument("view '" + samples.name + "': sample " + std::to_string(i) + " names superpixel " +
                                  std::to_string(s.superpixel) + " but the segmentation has " + std::to_string(count));
    if (usable(s)) out[static_cast<std::size_t>(s.superpixel)].push_back(static_cast<int>(i));
  }
  return out;
}

double weighted_median(std::vector<std::pair<double, double>>& values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  double total = 0;
  for (const auto& v : values) total += v.second;
  // Non-positive total weight: fall back to the unweighted lower median.
  if (!(total > 0)) return values[(values.size() - 1) / 2].first;
  double acc = 0;
  for (const auto& v : values) {
    acc += v.second;
    if (acc >= 0.5 * total) return v.first;
  }
  return values.back().first;
}

std::uint64_t item_seed(std::uint64_t seed, std::string_view view, std::uint64_t item) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (const char c : view) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  SplitMix64 a(seed ^ h);
  SplitMix64 b(a.next() ^ item);
  return b.next();
}

}  // namespace ibrflow::depth_synthesis
