// Depth synthesis on constructed segmentations with known answers.
#include "ibrflow/depth_synthesis/support.h"
#include "ibrflow/depth_synthesis/synthesis.h"
#include "ibrflow_test/grid_view.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <random>
#include <set>

using namespace ibrflow;
using namespace ibrflow::depth_synthesis;
using test::add_samples;
using test::grid_view;
using test::mix_hist;

namespace {

// Synthetic samples of superpixel `id` (all must share one depth).
std::vector<data::DepthSample> synthetic_of(const data::DepthSampleView& v, int id) {
  std::vector<data::DepthSample> out;
  for (const auto& s : v.samples)
    if (s.superpixel == id && (s.flags & data::kSampleSynthetic)) out.push_back(s);
  return out;
}

double depth_of(const data::DepthSampleView& v, int id) {
  const auto s = synthetic_of(v, id);
  return s.empty() ? 0.0 : s.front().depth;
}

double path(const data::SuperpixelView& v, std::initializer_list<int> ids) {
  double c = 0;
  const int* prev = nullptr;
  for (const int& id : ids) {
    if (prev)
      c += chi2_distance(v.superpixels[static_cast<std::size_t>(*prev)].hist,
                         v.superpixels[static_cast<std::size_t>(id)].hist);
    prev = &id;
  }
  return c;
}

}  // namespace

TEST(Chi2, SymmetricZeroForIdenticalAndBounded) {
  const auto a = mix_hist(0.2), b = mix_hist(0.7);
  EXPECT_DOUBLE_EQ(chi2_distance(a, a), 0.0);
  EXPECT_NEAR(chi2_distance(a, b), chi2_distance(b, a), 1e-15);
  // Disjoint histograms: 2 per channel.
  EXPECT_NEAR(chi2_distance(mix_hist(0), mix_hist(1)), 6.0, 1e-6);
  // Past the bound the partial sum is returned: still above it.
  EXPECT_GT(chi2_distance(mix_hist(0), mix_hist(1), 0.5), 0.5);
  EXPECT_DOUBLE_EQ(chi2_distance({}, {}), 0.0);
}

TEST(Synthesis, TargetWithoutPathStaysWithoutDepth) {
  // 0 - 1 | 2 - 3: 0 and 1 have depth, the right pair is cut off.
  auto v = grid_view(4, 1, 10, 10);
  test::cut(v, 1, 2);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 4.0, 5);
  add_samples(s, v, 1, 4.0, 5);
  SynthesisStats st;
  const auto out = synthesize_depth(v, s, {}, &st);
  EXPECT_EQ(out.samples.size(), s.samples.size());
  EXPECT_EQ(st.with_depth, 2);
  EXPECT_EQ(st.filled, 0);
  EXPECT_EQ(st.left, 2);
}

TEST(Synthesis, TargetWithoutNeighboursWithDepthGetsDepthAlongAPath) {
  // 0 (depth) - 1 - 2 - 3: 3's only neighbour has no depth either.
  const auto v = grid_view(4, 1, 10, 10);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 7.5, 5);
  SynthesisStats st;
  const auto out = synthesize_depth(v, s, {}, &st);
  EXPECT_EQ(st.filled, 3);
  EXPECT_EQ(st.left, 0);
  for (int id : {1, 2, 3}) EXPECT_DOUBLE_EQ(depth_of(out, id), 7.5) << id;
}

TEST(Synthesis, DepthIsInversePathCostWeightedMeanOfSourceMedians) {
  // A row: A(10) - T - B(11) - C(12); T's sources: A, B, then C via B.
  auto v = grid_view(4, 1, 10, 10);
  v.superpixels[0].hist = mix_hist(0.10);  // A
  v.superpixels[1].hist = mix_hist(0.20);  // T
  v.superpixels[2].hist = mix_hist(0.35);  // B
  v.superpixels[3].hist = mix_hist(0.45);  // C
  // A is left of T: grid order 0 1 2 3 = A T B C.
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 10.0, 5);
  add_samples(s, v, 2, 11.0, 3);
  add_samples(s, v, 2, 10.5, 2);  // B's median (lower, equal weights) is 11
  add_samples(s, v, 3, 12.0, 5);
  const double pa = path(v, {1, 0}), pb = path(v, {1, 2}), pc = path(v, {1, 2, 3});
  const double wa = 1 / (1e-6 + pa), wb = 1 / (1e-6 + pb), wc = 1 / (1e-6 + pc);
  const double expected = (wa * 10 + wb * 11 + wc * 12) / (wa + wb + wc);
  const auto out = synthesize_depth(v, s, {});
  EXPECT_NEAR(depth_of(out, 1), expected, 1e-9);
}

TEST(Synthesis, SourcesAtDifferentDepthsUseTheNearestOnly) {
  auto v = grid_view(3, 1, 10, 10);
  v.superpixels[0].hist = mix_hist(0.15);
  v.superpixels[1].hist = mix_hist(0.2);
  v.superpixels[2].hist = mix_hist(0.4);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 5.0, 5);
  add_samples(s, v, 2, 20.0, 5);
  const auto out = synthesize_depth(v, s, {});
  EXPECT_DOUBLE_EQ(depth_of(out, 1), 5.0);  // 0 is nearer in appearance
  SynthesisParams loose;
  loose.depth_ratio = 10;
  const double got = depth_of(synthesize_depth(v, s, loose), 1);
  EXPECT_GT(got, 5.0);
  EXPECT_LT(got, 20.0);
}

TEST(Synthesis, SecondPassBorrowsFromFilledTargets) {
  // S(depth) - T1 - T2; T2 looks like T1 but unlike S beyond max_chi2.
  auto v = grid_view(3, 1, 10, 10);
  v.superpixels[0].hist = mix_hist(0.0);
  v.superpixels[1].hist = mix_hist(0.3);
  v.superpixels[2].hist = mix_hist(0.6);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 3.0, 5);
  SynthesisParams p;
  p.max_chi2 = 0.5 * (chi2_distance(mix_hist(0.0), mix_hist(0.3)) + chi2_distance(mix_hist(0.0), mix_hist(0.6)));
  ASSERT_LT(chi2_distance(mix_hist(0.3), mix_hist(0.6)), p.max_chi2);
  p.passes = 1;
  SynthesisStats one;
  synthesize_depth(v, s, p, &one);
  EXPECT_EQ(one.filled, 1);
  EXPECT_EQ(one.left, 1);
  p.passes = 2;
  SynthesisStats two;
  const auto out = synthesize_depth(v, s, p, &two);
  EXPECT_EQ(two.filled, 2);
  EXPECT_EQ(two.filled_per_pass, (std::vector<int>{1, 1}));
  EXPECT_DOUBLE_EQ(depth_of(out, 2), 3.0);
}

TEST(Synthesis, MaxPathCostKeepsSkyWithoutDepth) {
  // Facade(depth) - sky: the same-looking candidate is across a strong edge.
  auto v = grid_view(3, 1, 10, 10);
  v.superpixels[0].hist = mix_hist(0.0);  // facade, like the sky in colour...
  v.superpixels[1].hist = mix_hist(1.0);  // ...but reached only through this
  v.superpixels[2].hist = mix_hist(0.0);  // sky
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 3.0, 5);
  add_samples(s, v, 1, 3.0, 5);
  SynthesisParams p;
  p.max_chi2 = 6.0;
  p.max_path_cost = 5.0;  // the edge 2-1 costs 6
  SynthesisStats st;
  synthesize_depth(v, s, p, &st);
  EXPECT_EQ(st.left, 1);
  p.max_path_cost = 100;
  synthesize_depth(v, s, p, &st);
  EXPECT_EQ(st.filled, 1);
}

TEST(Synthesis, SamplesLieInsideTheTargetAndRealOnesAreKept) {
  const auto v = grid_view(2, 2, 12, 9);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 2.0, 4);
  add_samples(s, v, 3, 2.5, 1);  // too few: 3 is a target, its sample stays
  data::DepthSample stale;       // an earlier synthesis run's sample
  stale.superpixel = 1;
  stale.xy = {13.5, 0.5};
  stale.depth = 99;
  stale.flags = data::kSampleSynthetic;
  s.samples.push_back(stale);
  SynthesisParams p;
  p.samples_per_target = 15;
  p.synthetic_weight = 0.25;
  const auto out = synthesize_depth(v, s, p);
  ASSERT_GE(out.samples.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(out.samples[i].superpixel, s.samples[i].superpixel);
    EXPECT_EQ(out.samples[i].xy, s.samples[i].xy);
    EXPECT_EQ(out.samples[i].depth, s.samples[i].depth);
    EXPECT_EQ(out.samples[i].flags, data::kSampleReal);
  }
  EXPECT_EQ(out.samples.size(), 5u + 3u * 15u);
  for (const int id : {1, 2, 3}) {
    const auto syn = synthetic_of(out, id);
    ASSERT_EQ(syn.size(), 15u) << id;
    std::set<std::pair<double, double>> distinct;
    for (const auto& x : syn) {
      EXPECT_EQ(v.labels.at<int>(static_cast<int>(x.xy.y()), static_cast<int>(x.xy.x())), id);
      EXPECT_EQ(x.xy.x() - std::floor(x.xy.x()), 0.5);
      EXPECT_DOUBLE_EQ(x.weight, 0.25);
      EXPECT_DOUBLE_EQ(x.depth, 2.0);
      distinct.emplace(x.xy.x(), x.xy.y());
    }
    EXPECT_EQ(distinct.size(), 15u);
  }
}

TEST(Synthesis, TinyTargetGetsOneSamplePerPixel) {
  const auto v = grid_view(2, 1, 2, 2);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 1.0, 4);
  const auto out = synthesize_depth(v, s, {});
  EXPECT_EQ(synthetic_of(out, 1).size(), 4u);
}

TEST(Synthesis, HasDepthNeedsMinSamplesAndMinFraction) {
  const auto v = grid_view(2, 1, 20, 20);  // 400 px each
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 1.0, 10);
  SynthesisParams p;
  SynthesisStats st;
  synthesize_depth(v, s, p, &st);  // max(3, 0.5 % of 400 = 2) = 3
  EXPECT_EQ(st.with_depth, 1);
  p.min_fraction = 0.05;  // 20 samples
  synthesize_depth(v, s, p, &st);
  EXPECT_EQ(st.with_depth, 0);
  p.min_fraction = 0;
  p.min_samples = 11;
  synthesize_depth(v, s, p, &st);
  EXPECT_EQ(st.with_depth, 0);
}

TEST(Synthesis, OneSuperpixel) {
  const auto v = grid_view(1, 1, 16, 16);
  data::DepthSampleView none{"0000", {}};
  SynthesisStats st;
  EXPECT_TRUE(synthesize_depth(v, none, {}, &st).samples.empty());
  EXPECT_EQ(st.left, 1);
  data::DepthSampleView some{"0000", {}};
  add_samples(some, v, 0, 3.0, 5);
  EXPECT_EQ(synthesize_depth(v, some, {}, &st).samples.size(), 5u);
  EXPECT_EQ(st.with_depth, 1);
  EXPECT_EQ(st.left, 0);
}

TEST(Synthesis, EmptyView) {
  data::SuperpixelView v;
  v.name = "0000";
  SynthesisStats st;
  EXPECT_TRUE(synthesize_depth(v, {"0000", {}}, {}, &st).samples.empty());
  EXPECT_EQ(st.superpixels, 0);
}

namespace {

// gx x gy superpixels of 4 x 4 px, 70 % with depth; colour drifts across
// the image as in photos (the most similar superpixels are mostly nearby),
// with a checkerboard of darker blocks so paths also cross colour edges.
std::pair<data::SuperpixelView, data::DepthSampleView> big_view(int gx, int gy) {
  auto v = grid_view(gx, gy, 4, 4);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  data::DepthSampleView s{"0000", {}};
  for (auto& sp : v.superpixels) {
    const int x = sp.id % gx, y = sp.id / gx;
    const double t = 0.6 * x / gx + 0.3 * ((x / 25 + y / 20) % 2) + 0.02 * u(rng);
    sp.hist = mix_hist(t);
    if (u(rng) < 0.7) add_samples(s, v, sp.id, 1.0 + t + 0.01 * u(rng), 3);
  }
  return {v, s};
}

}  // namespace

TEST(Synthesis, FiftyThousandSuperpixels) {
  // A 1000 x 800 image.
  const auto [v, s] = big_view(250, 200);
  SynthesisStats st;
  const auto out = synthesize_depth(v, s, {}, &st);
  EXPECT_EQ(st.superpixels, 50000);
  EXPECT_EQ(st.with_depth + st.filled + st.left, 50000);
  EXPECT_GT(st.filled, 10000);
  EXPECT_EQ(out.samples.size(), s.samples.size() + st.samples_added);
}

TEST(Synthesis, DeterministicAcrossRunsAndThreadCounts) {
  const auto big = big_view(60, 50);
  const auto& v = big.first;
  const auto& s = big.second;
  const auto a = synthesize_depth(v, s, {});
  const auto b = synthesize_depth(v, s, {});
  data::DepthSampleView c;
  tbb::task_arena one(1);
  one.execute([&] { c = synthesize_depth(v, s, {}); });
  ASSERT_EQ(a.samples.size(), b.samples.size());
  ASSERT_EQ(a.samples.size(), c.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_EQ(a.samples[i].xy, b.samples[i].xy);
    EXPECT_EQ(a.samples[i].depth, b.samples[i].depth);
    EXPECT_EQ(a.samples[i].xy, c.samples[i].xy);
    EXPECT_EQ(a.samples[i].depth, c.samples[i].depth);
  }
  // Another seed moves the synthetic samples, not their depths.
  SynthesisParams p;
  p.seed = 2;
  const auto d = synthesize_depth(v, s, p);
  ASSERT_EQ(d.samples.size(), a.samples.size());
  std::size_t moved = 0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_EQ(a.samples[i].depth, d.samples[i].depth);
    moved += a.samples[i].xy != d.samples[i].xy;
  }
  EXPECT_GT(moved, 0u);
}

TEST(Synthesis, InconsistentInputIsRefused) {
  auto v = grid_view(2, 1, 4, 4);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 1.0, 3);
  s.samples[0].superpixel = 7;
  EXPECT_THROW(synthesize_depth(v, s, {}), std::invalid_argument);
  s.samples[0].superpixel = 0;
  v.superpixels[1].hist.pop_back();
  EXPECT_THROW(synthesize_depth(v, s, {}), std::invalid_argument);
  v = grid_view(2, 1, 4, 4);
  v.labels = cv::Mat();
  EXPECT_THROW(synthesize_depth(v, s, {}), std::invalid_argument);
}

TEST(Synthesis, UnusableSamplesDoNotGiveDepth) {
  const auto v = grid_view(2, 1, 4, 4);
  data::DepthSampleView s{"0000", {}};
  add_samples(s, v, 0, 1.0, 3);
  s.samples[0].depth = std::nan("");
  s.samples[1].weight = 0;
  SynthesisStats st;
  synthesize_depth(v, s, {}, &st);
  EXPECT_EQ(st.with_depth, 0);
}

TEST(Support, WeightedMedian) {
  std::vector<std::pair<double, double>> v{{3, 1}, {1, 1}, {2, 1}, {4, 1}};
  EXPECT_EQ(depth_synthesis::weighted_median(v), 2);
  v = {{1, 1}, {10, 5}};
  EXPECT_EQ(depth_synthesis::weighted_median(v), 10);
  v.clear();
  EXPECT_EQ(depth_synthesis::weighted_median(v), 0);
}

TEST(Synthesis, CandidatePruningMatchesAFullScan) {
  // Histograms off 1 in sum turn the mean-bound pruning off; scaling every
  // histogram by 1.001 scales every chi² alike, so rankings, and hence the
  // candidate sets and depths, must be those of the pruned scan.
  auto v = grid_view(30, 30, 3, 3);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(0, 1);
  data::DepthSampleView s{"0000", {}};
  auto bumps = [&](double scale) {
    for (auto& sp : v.superpixels) {
      std::mt19937 r(static_cast<unsigned>(sp.id));
      std::uniform_real_distribution<double> c(0, test::kBins - 1);
      for (int ch = 0; ch < 3; ++ch) {
        const double m = c(r);
        double sum = 0;
        for (int k = 0; k < test::kBins; ++k) sum += std::exp(-0.5 * (k - m) * (k - m));
        for (int k = 0; k < test::kBins; ++k)
          sp.hist[static_cast<std::size_t>(ch * test::kBins + k)] =
              static_cast<float>(scale * std::exp(-0.5 * (k - m) * (k - m)) / sum);
      }
    }
  };
  for (const auto& sp : v.superpixels)
    if (u(rng) < 0.5) add_samples(s, v, sp.id, 1 + 9 * u(rng), 3);
  SynthesisParams p;
  p.max_chi2 = 6;
  p.max_path_cost = 1e9;
  p.depth_ratio = 1e6;
  p.candidates = 10;
  bumps(1.0);
  SynthesisStats pruned_stats, full_stats;
  const auto pruned = synthesize_depth(v, s, p, &pruned_stats);
  bumps(1.001);
  const auto full = synthesize_depth(v, s, p, &full_stats);
  EXPECT_GT(pruned_stats.filled, 300);
  EXPECT_EQ(pruned_stats.filled, full_stats.filled);
  ASSERT_EQ(pruned.samples.size(), full.samples.size());
  for (std::size_t i = 0; i < pruned.samples.size(); ++i) {
    EXPECT_EQ(pruned.samples[i].superpixel, full.samples[i].superpixel);
    EXPECT_NEAR(pruned.samples[i].depth, full.samples[i].depth, 1e-6 * pruned.samples[i].depth);
  }
}
