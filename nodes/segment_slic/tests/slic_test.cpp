// SLIC segmentation and superpixel features, called directly.
#include "ibrflow/segment_slic/slic.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numeric>
#include <queue>
#include <set>

using namespace ibrflow;
using namespace ibrflow::segment_slic;

namespace {

// Colour patches with soft edges and mild noise: something SLIC can follow,
// unlike pure noise (where plain SLIC collapses to a few superpixels).
cv::Mat patches(int w, int h, int seed = 3) {
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  cv::Mat small(std::max(1, h / 24), std::max(1, w / 24), CV_8UC3);
  rng.fill(small, cv::RNG::UNIFORM, 0, 256);
  cv::Mat img;
  cv::resize(small, img, {w, h}, 0, 0, cv::INTER_NEAREST);
  cv::GaussianBlur(img, img, {5, 5}, 0);
  cv::Mat noise(h, w, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 12);
  img += noise;
  return img;
}

// Every id 0..K-1 used, nothing else.
void expect_contiguous(const data::SuperpixelView& v) {
  const int k = static_cast<int>(v.superpixels.size());
  ASSERT_GE(k, 1);
  std::vector<int> seen(static_cast<std::size_t>(k), 0);
  for (int y = 0; y < v.labels.rows; ++y)
    for (int x = 0; x < v.labels.cols; ++x) {
      const int id = v.labels.at<int>(y, x);
      ASSERT_TRUE(id >= 0 && id < k) << id;
      ++seen[static_cast<std::size_t>(id)];
    }
  for (int i = 0; i < k; ++i)
    EXPECT_EQ(seen[static_cast<std::size_t>(i)], v.superpixels[static_cast<std::size_t>(i)].pixels) << i;
}

// Number of 4-connected components of label `id`.
int components(const cv::Mat& L, int id, const cv::Rect& box) {
  cv::Mat seen(L.size(), CV_8U, cv::Scalar(0));
  int n = 0;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (L.at<int>(y, x) != id || seen.at<std::uint8_t>(y, x)) continue;
      ++n;
      std::queue<cv::Point> q;
      q.push({x, y});
      seen.at<std::uint8_t>(y, x) = 1;
      while (!q.empty()) {
        const cv::Point p = q.front();
        q.pop();
        for (const cv::Point d : {cv::Point(1, 0), cv::Point(-1, 0), cv::Point(0, 1), cv::Point(0, -1)}) {
          const cv::Point r = p + d;
          if (r.x < 0 || r.y < 0 || r.x >= L.cols || r.y >= L.rows) continue;
          if (L.at<int>(r) != id || seen.at<std::uint8_t>(r)) continue;
          seen.at<std::uint8_t>(r) = 1;
          q.push(r);
        }
      }
    }
  return n;
}

void expect_features_consistent(const data::SuperpixelView& v, int bins) {
  const cv::Mat& L = v.labels;
  // Adjacency by brute force, to compare with what segment_slic found.
  std::vector<std::set<int>> adj(v.superpixels.size());
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x) {
      const int a = L.at<int>(y, x);
      if (x + 1 < L.cols && L.at<int>(y, x + 1) != a)
        adj[a].insert(L.at<int>(y, x + 1)), adj[L.at<int>(y, x + 1)].insert(a);
      if (y + 1 < L.rows && L.at<int>(y + 1, x) != a)
        adj[a].insert(L.at<int>(y + 1, x)), adj[L.at<int>(y + 1, x)].insert(a);
    }
  long long pixels = 0;
  for (const auto& s : v.superpixels) {
    pixels += s.pixels;
    EXPECT_EQ(std::vector<int>(adj[s.id].begin(), adj[s.id].end()), s.neighbours) << s.id;
    for (int n : s.neighbours) {
      EXPECT_NE(n, s.id);
      const auto& back = v.superpixels[static_cast<std::size_t>(n)].neighbours;
      EXPECT_TRUE(std::binary_search(back.begin(), back.end(), s.id)) << "asymmetric " << s.id << "-" << n;
    }
    ASSERT_EQ(s.hist.size(), static_cast<std::size_t>(3 * bins));
    for (int ch = 0; ch < 3; ++ch) {
      const double sum = std::accumulate(s.hist.begin() + ch * bins, s.hist.begin() + (ch + 1) * bins, 0.0);
      EXPECT_NEAR(sum, 1.0, 1e-5) << s.id << " channel " << ch;
    }
    EXPECT_GE(s.centroid.x(), s.bbox.x);
    EXPECT_LE(s.centroid.x(), s.bbox.x + s.bbox.width);
    EXPECT_GE(s.centroid.y(), s.bbox.y);
    EXPECT_LE(s.centroid.y(), s.bbox.y + s.bbox.height);
    EXPECT_GE(s.mean_lab.x(), 0.0);
    EXPECT_LE(s.mean_lab.x(), 100.0);
    EXPECT_EQ(cv::countNonZero(L(s.bbox) == s.id), s.pixels) << "pixels outside the bbox of " << s.id;
  }
  EXPECT_EQ(pixels, static_cast<long long>(L.total()));
}

}  // namespace

TEST(Slic, LabelsContiguousAndCountNearTarget) {
  const cv::Mat img = patches(320, 240);
  for (const auto algo : {SlicAlgorithm::Slic, SlicAlgorithm::Slico, SlicAlgorithm::Mslic}) {
    SlicParams p;
    p.algorithm = algo;
    p.count = 300;
    const auto v = segment(img, p);
    expect_contiguous(v);
    const auto k = static_cast<double>(v.superpixels.size());
    EXPECT_GE(k, 150) << to_string(algo);
    EXPECT_LE(k, 450) << to_string(algo);
  }
}

TEST(Slic, EverySuperpixelIsConnected) {
  SlicParams p;
  p.count = 400;
  const auto v = segment(patches(256, 192, 5), p);
  for (const auto& s : v.superpixels) EXPECT_EQ(components(v.labels, s.id, s.bbox), 1) << s.id;
}

TEST(Slic, FeaturesMatchTheLabels) {
  SlicParams p;
  p.count = 250;
  p.hist_bins = 16;
  expect_features_consistent(segment(patches(200, 150, 7), p), 16);
}

TEST(Slic, Deterministic) {
  const cv::Mat img = patches(160, 120, 9);
  SlicParams p;
  p.count = 120;
  const cv::Mat before = img.clone();
  const auto a = segment(img, p), b = segment(img, p);
  EXPECT_EQ(cv::norm(img, before, cv::NORM_INF), 0.0) << "the input was modified (blurred in place?)";
  ASSERT_EQ(a.superpixels.size(), b.superpixels.size());
  EXPECT_EQ(cv::norm(a.labels, b.labels, cv::NORM_INF), 0.0);
  for (std::size_t k = 0; k < a.superpixels.size(); ++k) {
    EXPECT_EQ(a.superpixels[k].hist, b.superpixels[k].hist);
    EXPECT_EQ(a.superpixels[k].neighbours, b.superpixels[k].neighbours);
  }
}

TEST(Slic, OnePixelImage) {
  const cv::Mat img(1, 1, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto v = segment(img, SlicParams{});
  ASSERT_EQ(v.superpixels.size(), 1u);
  const auto& s = v.superpixels[0];
  EXPECT_EQ(s.pixels, 1);
  EXPECT_EQ(s.centroid, Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(s.bbox, cv::Rect(0, 0, 1, 1));
  EXPECT_TRUE(s.neighbours.empty());
  EXPECT_NEAR(s.mean_lab.x(), 100.0, 1e-9);  // white in CIE units
  EXPECT_NEAR(s.mean_lab.y(), 0.0, 1.0);
  expect_features_consistent(v, 20);
}

TEST(Slic, FlatImage) {
  const cv::Mat img(48, 64, CV_8UC3, cv::Scalar(40, 90, 200));
  SlicParams p;
  p.count = 48;
  const auto v = segment(img, p);
  expect_contiguous(v);
  expect_features_consistent(v, 20);
  for (const auto& s : v.superpixels) EXPECT_LT((s.mean_lab - v.superpixels[0].mean_lab).norm(), 1e-9);
}

TEST(Slic, CountLargerThanPixelsGivesOnePerPixel) {
  SlicParams p;
  p.count = 1000;
  const auto v = segment(patches(10, 8), p);
  EXPECT_EQ(v.superpixels.size(), 80u);
  expect_contiguous(v);
  expect_features_consistent(v, 20);
}

TEST(Slic, FiftyThousandSuperpixelsOnOneMegapixel) {
  SlicParams p;
  p.count = 50'000;
  const auto v = segment(patches(1000, 1000, 11), p);
  expect_contiguous(v);
  EXPECT_GE(v.superpixels.size(), 25'000u);
  EXPECT_LE(v.superpixels.size(), 75'000u);
}

TEST(Slic, RegionSizeMode) {
  SlicParams p;
  p.by_size = true;
  p.region_size = 10;
  EXPECT_EQ(slic_region_size({200, 100}, p), 10);
  const auto v = segment(patches(200, 100), p);
  EXPECT_GE(v.superpixels.size(), 100u);
  EXPECT_LE(v.superpixels.size(), 300u);
  p.region_size = 500;  // larger than the image: clamped to its shorter side
  EXPECT_EQ(slic_region_size({200, 100}, p), 100);
  EXPECT_GE(segment(patches(200, 100), p).superpixels.size(), 1u);
}

TEST(Slic, RegionSizeFromCount) {
  SlicParams p;
  p.count = 2400;
  EXPECT_EQ(slic_region_size({1200, 800}, p), 20);  // S = sqrt(pixels / count)
  p.count = 1;
  EXPECT_EQ(slic_region_size({30, 7}, p), 7);
  p.count = 1'000'000;
  EXPECT_EQ(slic_region_size({30, 7}, p), 1);
}

// OpenCV segfaults on some small sizes; sweep them so a change of the clamps
// is caught here and not in a user's graph.
TEST(Slic, SmallImagesNeverCrash) {
  for (const auto algo : {SlicAlgorithm::Slic, SlicAlgorithm::Slico, SlicAlgorithm::Mslic})
    for (int w : {1, 2, 3, 5, 8, 13})
      for (int h : {1, 2, 4, 7, 12})
        for (int count : {1, 2, 3, 5, 10, 40, 1000}) {
          SlicParams p;
          p.algorithm = algo;
          p.count = count;
          cv::Mat img(h, w, CV_8UC3);
          cv::RNG(static_cast<std::uint64_t>(w * 100 + h)).fill(img, cv::RNG::UNIFORM, 0, 256);
          const auto v = segment(img, p);
          ASSERT_GE(v.superpixels.size(), 1u) << w << "x" << h << " count " << count;
          expect_contiguous(v);
        }
}

TEST(Slic, GreyAndBgraInputs) {
  cv::Mat grey(40, 60, CV_8UC1, cv::Scalar(100)), bgra(40, 60, CV_8UC4, cv::Scalar(1, 2, 3, 255));
  SlicParams p;
  p.count = 20;
  EXPECT_GE(segment(grey, p).superpixels.size(), 1u);
  EXPECT_GE(segment(bgra, p).superpixels.size(), 1u);
  EXPECT_THROW(segment(cv::Mat(4, 4, CV_32FC3), p), std::invalid_argument);
}

TEST(Slic, CompactLabels) {
  cv::Mat L = (cv::Mat_<int>(2, 3) << 7, 7, 900, -4, 900, 7);
  EXPECT_EQ(compact_labels(L), 3);
  const cv::Mat want = (cv::Mat_<int>(2, 3) << 0, 0, 1, 2, 1, 0);
  EXPECT_EQ(cv::norm(L, want, cv::NORM_INF), 0.0);
}

TEST(Slic, BoundaryOverlayMarksBorders) {
  const cv::Mat img(3, 4, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Mat L = (cv::Mat_<int>(3, 4) << 0, 0, 1, 1, 0, 0, 1, 1, 2, 2, 2, 2);
  const cv::Mat o = boundary_overlay(img, L);
  EXPECT_NE(o.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 0));  // right neighbour differs
  EXPECT_EQ(o.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(o.at<cv::Vec3b>(1, 3), cv::Vec3b(0, 0, 0));  // lower neighbour differs
  EXPECT_EQ(o.at<cv::Vec3b>(2, 3), cv::Vec3b(0, 0, 0));
}
