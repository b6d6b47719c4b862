#include "ibrflow/depth_synthesis/synthesis.h"

#include "ibrflow/depth_synthesis/support.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <string>

namespace ibrflow::depth_synthesis {

using depth_synthesis::PixelIndex;

void SynthesisStats::add(const SynthesisStats& o) {
  superpixels += o.superpixels;
  with_depth += o.with_depth;
  filled += o.filled;
  left += o.left;
  samples_added += o.samples_added;
  if (filled_per_pass.size() < o.filled_per_pass.size()) filled_per_pass.resize(o.filled_per_pass.size(), 0);
  for (std::size_t i = 0; i < o.filled_per_pass.size(); ++i) filled_per_pass[i] += o.filled_per_pass[i];
}

double chi2_distance(std::span<const float> h, std::span<const float> g, double bound) {
  // ε keeps empty bins (h = g = 0) from dividing by zero; they add nothing.
  constexpr double kEps = 1e-10;
  const std::size_t n = std::min(h.size(), g.size());
  double sum = 0;
  std::size_t i = 0;
  // Checking the bound every 8 bins keeps the inner loop branch-free enough
  // to vectorise while still cutting most of a dissimilar pair's work.
  while (i < n) {
    const std::size_t end = std::min(n, i + 8);
    for (; i < end; ++i) {
      const double a = h[i], b = g[i], d = a - b;
      sum += d * d / (a + b + kEps);
    }
    if (sum > bound) return sum;
  }
  return sum;
}

namespace {

// The superpixel adjacency graph in CSR form; an edge costs the chi² distance
// of its ends' histograms. Neighbour lists are symmetrised (a writer may list
// an adjacency on one side only) and deduplicated.
struct Graph {
  std::vector<int> start, to;
  std::vector<double> cost;
};

Graph build_graph(const std::vector<data::Superpixel>& sps) {
  const int n = static_cast<int>(sps.size());
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    for (const int j : sps[static_cast<std::size_t>(i)].neighbours) {
      if (j < 0 || j >= n || j == i) continue;
      adj[static_cast<std::size_t>(i)].push_back(j);
      adj[static_cast<std::size_t>(j)].push_back(i);
    }
  Graph g;
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) {
    auto& a = adj[static_cast<std::size_t>(i)];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    g.start[static_cast<std::size_t>(i) + 1] = g.start[static_cast<std::size_t>(i)] + static_cast<int>(a.size());
  }
  g.to.reserve(static_cast<std::size_t>(g.start.back()));
  g.cost.reserve(static_cast<std::size_t>(g.start.back()));
  for (int i = 0; i < n; ++i)
    for (const int j : adj[static_cast<std::size_t>(i)]) {
      g.to.push_back(j);
      g.cost.push_back(chi2_distance(sps[static_cast<std::size_t>(i)].hist, sps[static_cast<std::size_t>(j)].hist));
    }
  return g;
}

// Per-thread search state, reset in O(1) per target by bumping `stamp`.
struct Scratch {
  std::vector<std::uint32_t> candidate, settled, reached;
  std::vector<double> dist;
  std::uint32_t stamp = 0;
  std::vector<std::pair<double, int>> heap;  // candidate scan: max-heap on (chi², id)

  void begin(std::size_t n) {
    if (candidate.size() != n) {
      candidate.assign(n, 0);
      settled.assign(n, 0);
      reached.assign(n, 0);
      dist.assign(n, 0);
      stamp = 0;
    }
    ++stamp;
  }
};

// The superpixels with depth at the start of a pass, sorted by the mean bin
// of their first (L) histogram channel, so a target's most similar ones are
// found without a chi² against every one: for a channel of B bins summing
// to 1, |Δmean| ≤ (B−1)/2 · L1 and L1² ≤ chi² · Σ(h+g+ε) (Cauchy–Schwarz),
// hence chi² ≥ 4 Δmean² / ((B−1)² (2 + Bε)) per channel, a bound that ends
// the sweep once it passes the current 40th best. Exact: the same set as a
// full scan. Histograms that are not normalised fall back to the full scan.
class CandidateIndex {
 public:
  CandidateIndex(const std::vector<data::Superpixel>& sps, const std::vector<int>& with_depth) : sps_(sps) {
    const std::size_t len = sps.empty() ? 0 : sps[0].hist.size();
    bins_ = len / 3;
    prunable_ = len > 3 && len % 3 == 0;
    means_.resize(sps.size() * 3, 0.0);
    for (std::size_t i = 0; i < sps.size() && prunable_; ++i)
      for (std::size_t c = 0; c < 3 && prunable_; ++c) {
        double sum = 0, mean = 0;
        for (std::size_t k = 0; k < bins_; ++k) {
          const double h = sps[i].hist[c * bins_ + k];
          sum += h;
          mean += static_cast<double>(k) * h;
        }
        prunable_ = std::abs(sum - 1.0) < kSumTolerance;
        means_[3 * i + c] = mean;
      }
    if (prunable_) {
      // Sums off 1 by up to kSumTolerance loosen both inequalities: the mean
      // difference by `slack_`, Σ(h+g) by 2 kSumTolerance; 0.999 covers the
      // rounding of the means.
      const double b1 = static_cast<double>(bins_) - 1.0;
      slack_ = b1 * kSumTolerance;
      k_ = 0.999 * 4.0 / (b1 * b1 * (2.0 + 2 * kSumTolerance + static_cast<double>(bins_) * 1e-10));
    }
    order_ = with_depth;
    if (prunable_)
      std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
        return means_[3 * static_cast<std::size_t>(a)] < means_[3 * static_cast<std::size_t>(b)];
      });
    key_.reserve(order_.size());
    for (const int i : order_) key_.push_back(prunable_ ? means_[3 * static_cast<std::size_t>(i)] : 0.0);
  }

  // The `cap` most similar superpixels to `t` with chi² ≤ max_chi2 as a
  // max-heap on (chi², id): ties go to the lower id whatever the scan order.
  void nearest(int t, std::size_t cap, double max_chi2, std::vector<std::pair<double, int>>& heap) const {
    heap.clear();
    const auto& ht = sps_[static_cast<std::size_t>(t)].hist;
    auto bound = [&] { return heap.size() == cap ? std::min(max_chi2, heap.front().first) : max_chi2; };
    auto offer = [&](int c) {
      const double b = bound();
      if (prunable_) {
        double lb = 0;
        for (std::size_t ch = 0; ch < 3; ++ch) {
          const double dm = means_[3 * static_cast<std::size_t>(t) + ch] - means_[3 * static_cast<std::size_t>(c) + ch];
          lb += lower_bound(dm);
        }
        if (lb > b) return;
      }
      const double d = chi2_distance(ht, sps_[static_cast<std::size_t>(c)].hist, b);
      if (d > b) return;
      const std::pair<double, int> item(d, c);
      if (heap.size() == cap) {
        if (!(item < heap.front())) return;
        std::pop_heap(heap.begin(), heap.end());
        heap.pop_back();
      }
      heap.push_back(item);
      std::push_heap(heap.begin(), heap.end());
    };
    if (!prunable_) {
      for (const int c : order_) offer(c);
      return;
    }
    // Sweep outwards from the target's mean, nearer side first, until the
    // bound from the first channel alone rules out everything further.
    const double m = means_[3 * static_cast<std::size_t>(t)];
    std::ptrdiff_t hi = std::lower_bound(key_.begin(), key_.end(), m) - key_.begin();
    std::ptrdiff_t lo = hi - 1;
    const auto n = static_cast<std::ptrdiff_t>(key_.size());
    while (lo >= 0 || hi < n) {
      const double dl = lo >= 0 ? m - key_[static_cast<std::size_t>(lo)] : std::numeric_limits<double>::infinity();
      const double dh = hi < n ? key_[static_cast<std::size_t>(hi)] - m : std::numeric_limits<double>::infinity();
      const bool low = dl <= dh;
      const double dm = low ? dl : dh;
      if (lower_bound(dm) > bound()) break;
      offer(order_[static_cast<std::size_t>(low ? lo-- : hi++)]);
    }
  }

 private:
  static constexpr double kSumTolerance = 1e-5;
  double lower_bound(double mean_difference) const {
    const double m = std::max(0.0, std::abs(mean_difference) - slack_);
    return k_ * m * m;
  }

  const std::vector<data::Superpixel>& sps_;
  std::size_t bins_ = 0;
  double slack_ = 0;
  bool prunable_ = false;
  double k_ = 0;
  std::vector<double> means_;  // 3 per superpixel
  std::vector<int> order_;     // with depth, by first-channel mean
  std::vector<double> key_;    // their first-channel means
};

struct Source {
  int id;
  double path;
};

class Synthesizer {
 public:
  Synthesizer(const SynthesisParams& p, const Graph& g, std::size_t n) : p_(p), g_(g), n_(n) {}

  // The synthesized depth of `target` from the superpixels that have depth at
  // the start of the pass (`depth` > 0), or NaN when none qualifies.
  double depth_of(int target, const CandidateIndex& index, const std::vector<double>& depth, Scratch& s) const {
    s.begin(n_);
    const std::size_t cap = static_cast<std::size_t>(std::max(p_.candidates, 0));
    if (cap == 0 || p_.sources <= 0) return std::nan("");
    auto& heap = s.heap;
    index.nearest(target, cap, p_.max_chi2, heap);
    if (heap.empty()) return std::nan("");
    for (const auto& [d, c] : heap) s.candidate[static_cast<std::size_t>(c)] = s.stamp;

    // Dijkstra from the target, stopped once `sources` candidates are settled
    // (or every candidate is, or nothing is left under max_path_cost).
    std::vector<Source> found;
    std::size_t candidates_left = heap.size();
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    queue.emplace(0.0, target);
    s.reached[static_cast<std::size_t>(target)] = s.stamp;
    s.dist[static_cast<std::size_t>(target)] = 0;
    while (!queue.empty()) {
      const auto [d, u] = queue.top();
      queue.pop();
      const auto uu = static_cast<std::size_t>(u);
      if (s.settled[uu] == s.stamp) continue;
      s.settled[uu] = s.stamp;
      if (s.candidate[uu] == s.stamp) {
        found.push_back({u, d});
        if (static_cast<int>(found.size()) >= p_.sources || --candidates_left == 0) break;
      }
      for (int e = g_.start[uu]; e < g_.start[uu + 1]; ++e) {
        const int v = g_.to[static_cast<std::size_t>(e)];
        const auto vv = static_cast<std::size_t>(v);
        const double nd = d + g_.cost[static_cast<std::size_t>(e)];
        if (nd > p_.max_path_cost || s.settled[vv] == s.stamp) continue;
        if (s.reached[vv] != s.stamp || nd < s.dist[vv]) {
          s.reached[vv] = s.stamp;
          s.dist[vv] = nd;
          queue.emplace(nd, v);
        }
      }
    }
    if (found.empty()) return std::nan("");

    double lo = depth[static_cast<std::size_t>(found[0].id)], hi = lo;
    for (const auto& f : found) {
      lo = std::min(lo, depth[static_cast<std::size_t>(f.id)]);
      hi = std::max(hi, depth[static_cast<std::size_t>(f.id)]);
    }
    // Sources at clearly different depths straddle an occlusion: averaging
    // them would float the target in between, so trust the nearest alone.
    if (hi > p_.depth_ratio * lo) return depth[static_cast<std::size_t>(found[0].id)];
    // ε bounds the weight of a zero-cost path (identical histograms).
    constexpr double kEps = 1e-6;
    double num = 0, den = 0;
    for (const auto& f : found) {
      const double w = 1.0 / (kEps + f.path);
      num += w * depth[static_cast<std::size_t>(f.id)];
      den += w;
    }
    return den > 0 ? num / den : depth[static_cast<std::size_t>(found[0].id)];
  }

 private:
  const SynthesisParams& p_;
  const Graph& g_;
  std::size_t n_;
};

std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0xFFFF;
  v = (v | (v << 8)) & 0x00FF00FF;
  v = (v | (v << 4)) & 0x0F0F0F0F;
  v = (v | (v << 2)) & 0x33333333;
  v = (v | (v << 1)) & 0x55555555;
  return v;
}

// `k` positions at pixel centres inside the superpixel, one per stratum of
// its pixels in Morton order, so they spread over its area rather than in
// rows, and are the same for the same seed.
void stratified_positions(std::span<const int> pixels, int width, int k, std::uint64_t seed,
                          std::vector<Eigen::Vector2d>& out) {
  out.clear();
  const std::size_t n = pixels.size();
  if (n == 0 || k <= 0) return;
  int x0 = width, y0 = std::numeric_limits<int>::max();
  for (const int p : pixels) {
    x0 = std::min(x0, p % width);
    y0 = std::min(y0, p / width);
  }
  std::vector<std::pair<std::uint32_t, int>> keyed;
  keyed.reserve(n);
  for (const int p : pixels) {
    const auto dx = static_cast<std::uint32_t>(p % width - x0);
    const auto dy = static_cast<std::uint32_t>(p / width - y0);
    keyed.emplace_back(spread_bits(dx) | (spread_bits(dy) << 1), p);
  }
  std::sort(keyed.begin(), keyed.end());
  const std::size_t m = std::min(n, static_cast<std::size_t>(k));
  depth_synthesis::SplitMix64 rng(seed);
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t lo = j * n / m, hi = (j + 1) * n / m;
    const int p = keyed[lo + rng.below(hi - lo)].second;
    out.emplace_back(p % width + 0.5, p / width + 0.5);
  }
}

void check_view(const data::SuperpixelView& view) {
  const auto& sps = view.superpixels;
  for (std::size_t i = 0; i < sps.size(); ++i) {
    if (sps[i].id != static_cast<int>(i))
      throw std::invalid_argument("view '" + view.name + "': superpixel at index " + std::to_string(i) + " has id " +
                                  std::to_string(sps[i].id));
    if (sps[i].hist.size() != sps[0].hist.size())
      throw std::invalid_argument("view '" + view.name + "': superpixel " + std::to_string(i) + " has a histogram of " +
                                  std::to_string(sps[i].hist.size()) + " bins, superpixel 0 has " +
                                  std::to_string(sps[0].hist.size()));
  }
  if (!sps.empty() && view.labels.empty())
    throw std::invalid_argument("view '" + view.name + "' has no label image; synthetic samples need pixel positions");
}

}  // namespace

data::DepthSampleView synthesize_depth(const data::SuperpixelView& view, const data::DepthSampleView& samples,
                                       const SynthesisParams& p, SynthesisStats* stats) {
  check_view(view);
  const int n = static_cast<int>(view.superpixels.size());
  const auto nn = static_cast<std::size_t>(n);
  const PixelIndex pixels(view.labels, n);
  const auto groups = depth_synthesis::samples_by_superpixel(samples, n);

  data::DepthSampleView out;
  out.name = samples.name.empty() ? view.name : samples.name;
  out.superpixels = n;
  for (const auto& s : samples.samples)
    if (!(s.flags & data::kSampleSynthetic)) out.samples.push_back(s);

  // depth[i] > 0: superpixel i has depth (real, or filled in an earlier pass).
  std::vector<double> depth(nn, 0.0);
  SynthesisStats st;
  st.superpixels = n;
  std::vector<std::pair<double, double>> values;
  for (std::size_t i = 0; i < nn; ++i) {
    values.clear();
    for (const int k : groups[i]) {
      const auto& s = samples.samples[static_cast<std::size_t>(k)];
      if (!(s.flags & data::kSampleSynthetic)) values.emplace_back(s.depth, s.weight);
    }
    const double need = std::max<double>(
        p.min_samples, std::ceil(p.min_fraction * static_cast<double>(pixels.pixels(static_cast<int>(i)).size())));
    if (!values.empty() && static_cast<double>(values.size()) >= need) {
      depth[i] = depth_synthesis::weighted_median(values);
      ++st.with_depth;
    }
  }

  const Graph graph = build_graph(view.superpixels);
  const Synthesizer synth(p, graph, nn);
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<int> filled;
  for (int pass = 0; pass < p.passes; ++pass) {
    std::vector<int> with_depth, targets;
    for (int i = 0; i < n; ++i) {
      if (depth[static_cast<std::size_t>(i)] > 0) with_depth.push_back(i);
      // A superpixel without pixels cannot hold samples, so it is no target.
      else if (!pixels.pixels(i).empty())
        targets.push_back(i);
    }
    if (targets.empty() || with_depth.empty()) break;
    const CandidateIndex index(view.superpixels, with_depth);
    std::vector<double> found(targets.size(), std::nan(""));
    // Targets only read the pass-start depths, so the result does not depend
    // on the order or the threads they run on.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size(), 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        Scratch& s = scratch.local();
                        for (std::size_t t = r.begin(); t < r.end(); ++t)
                          found[t] = synth.depth_of(targets[t], index, depth, s);
                      });
    int count = 0;
    for (std::size_t t = 0; t < targets.size(); ++t)
      if (std::isfinite(found[t]) && found[t] > 0) {
        depth[static_cast<std::size_t>(targets[t])] = found[t];
        filled.push_back(targets[t]);
        ++count;
      }
    st.filled_per_pass.push_back(count);
    if (count == 0) break;
  }

  std::sort(filled.begin(), filled.end());
  std::vector<Eigen::Vector2d> pos;
  for (const int t : filled) {
    stratified_positions(pixels.pixels(t), pixels.width(), p.samples_per_target,
                         depth_synthesis::item_seed(p.seed, view.name, static_cast<std::uint64_t>(t)), pos);
    for (const auto& xy : pos) {
      data::DepthSample s;
      s.superpixel = t;
      s.xy = xy;
      s.depth = depth[static_cast<std::size_t>(t)];
      s.weight = p.synthetic_weight;
      s.flags = data::kSampleSynthetic;
      out.samples.push_back(s);
    }
    st.samples_added += pos.size();
  }
  st.filled = static_cast<int>(filled.size());
  st.left = n - st.with_depth - st.filled;
  if (stats) *stats = st;
  return out;
}

}  // namespace ibrflow::depth_synthesis
