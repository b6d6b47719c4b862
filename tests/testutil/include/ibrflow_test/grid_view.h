// Constructed segmentations for the preprocessing tests: a grid of
// rectangular superpixels with exact labels, bounding boxes, centroids and
// 4-adjacency, and histograms set by hand.
#pragma once

#include "ibrflow/data/superpixels.h"

#include <string>

namespace ibrflow::test {

inline constexpr int kBins = 8;  // per Lab channel

// Mixture of two one-hot bins per channel: t = 0 and t = 1 are disjoint, so
// chi² between mixtures is a smooth function of the t's.
inline std::vector<float> mix_hist(double t, int bin_a = 0, int bin_b = 1) {
  std::vector<float> h(3 * kBins, 0.0f);
  for (int c = 0; c < 3; ++c) {
    h[static_cast<std::size_t>(c * kBins + bin_a)] += static_cast<float>(1 - t);
    h[static_cast<std::size_t>(c * kBins + bin_b)] += static_cast<float>(t);
  }
  return h;
}

// gx × gy superpixels of cw × ch pixels, row-major ids, all with histogram
// mix_hist(0).
inline data::SuperpixelView grid_view(int gx, int gy, int cw, int ch, const std::string& name = "0000") {
  data::SuperpixelView v;
  v.name = name;
  v.labels = cv::Mat(gy * ch, gx * cw, CV_32S);
  for (int y = 0; y < v.labels.rows; ++y)
    for (int x = 0; x < v.labels.cols; ++x) v.labels.at<int>(y, x) = (y / ch) * gx + x / cw;
  for (int j = 0; j < gy; ++j)
    for (int i = 0; i < gx; ++i) {
      data::Superpixel s;
      s.id = j * gx + i;
      s.pixels = cw * ch;
      s.bbox = cv::Rect(i * cw, j * ch, cw, ch);
      s.centroid = {i * cw + cw / 2.0, j * ch + ch / 2.0};
      s.hist = mix_hist(0);
      if (i > 0) s.neighbours.push_back(s.id - 1);
      if (i + 1 < gx) s.neighbours.push_back(s.id + 1);
      if (j > 0) s.neighbours.push_back(s.id - gx);
      if (j + 1 < gy) s.neighbours.push_back(s.id + gx);
      v.superpixels.push_back(std::move(s));
    }
  return v;
}

// Removes the adjacency between a and b (both sides).
inline void cut(data::SuperpixelView& v, int a, int b) {
  auto drop = [](std::vector<int>& l, int x) { std::erase(l, x); };
  drop(v.superpixels[static_cast<std::size_t>(a)].neighbours, b);
  drop(v.superpixels[static_cast<std::size_t>(b)].neighbours, a);
}

// `count` real samples at `depth` spread over superpixel `id`'s box.
inline void add_samples(data::DepthSampleView& out, const data::SuperpixelView& v, int id, double depth, int count,
                        double weight = 1.0) {
  const cv::Rect& b = v.superpixels[static_cast<std::size_t>(id)].bbox;
  for (int k = 0; k < count; ++k) {
    data::DepthSample s;
    s.superpixel = id;
    s.xy = {b.x + (k % b.width) + 0.5, b.y + ((k / b.width) % b.height) + 0.5};
    s.depth = depth;
    s.weight = weight;
    out.samples.push_back(s);
  }
}

}  // namespace ibrflow::test
