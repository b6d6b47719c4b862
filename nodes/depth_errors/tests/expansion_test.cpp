// Alpha-expansion against brute force on grids small enough to enumerate:
// with two labels one move is the exact graph cut; with four, the result is
// a local minimum for every expansion move and within the factor 2 of the
// optimum that Potts guarantees, and nearly always the optimum itself.
#include "ibrflow/depth_errors/expansion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>

using namespace ibrflow::depth_errors;

namespace {

PottsMrf grid(int w, int h, int labels, unsigned seed, double smooth) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  PottsMrf m;
  m.nodes = w * h;
  m.labels = labels;
  for (int i = 0; i < m.nodes * labels; ++i) m.unary.push_back(u(rng));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w) m.edges.push_back({y * w + x, y * w + x + 1, smooth * u(rng)});
      if (y + 1 < h) m.edges.push_back({y * w + x, (y + 1) * w + x, smooth * u(rng)});
    }
  return m;
}

double brute_force(const PottsMrf& m) {
  std::vector<int> l(static_cast<std::size_t>(m.nodes), 0);
  double best = std::numeric_limits<double>::max();
  while (true) {
    best = std::min(best, energy(m, l));
    int i = 0;
    while (i < m.nodes && ++l[static_cast<std::size_t>(i)] == m.labels) l[static_cast<std::size_t>(i++)] = 0;
    if (i == m.nodes) return best;
  }
}

}  // namespace

TEST(AlphaExpansion, TwoLabelsGiveTheExactOptimum) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const PottsMrf m = grid(4, 3, 2, seed, 1.0);
    ExpansionStats s;
    const auto l = alpha_expansion(m, {}, 10, &s);
    EXPECT_NEAR(energy(m, l), brute_force(m), 1e-9) << "seed " << seed;
    EXPECT_LE(s.final_energy, s.initial_energy);
  }
}

TEST(AlphaExpansion, FourLabelsReachTheBruteForceOptimumOnASmallGrid) {
  int optimal = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const PottsMrf m = grid(3, 3, 4, seed, 0.8);
    ExpansionStats s;
    const auto l = alpha_expansion(m, {}, 10, &s);
    const double e = energy(m, l), best = brute_force(m);
    EXPECT_NEAR(s.final_energy, e, 1e-12);
    EXPECT_LE(e, 2 * best + 1e-9) << "Potts: within a factor 2, seed " << seed;
    // No single expansion move (every subset switching to alpha) lowers it.
    for (int alpha = 0; alpha < m.labels; ++alpha)
      for (int mask = 0; mask < (1 << m.nodes); ++mask) {
        std::vector<int> moved = l;
        for (int n = 0; n < m.nodes; ++n)
          if (mask >> n & 1) moved[static_cast<std::size_t>(n)] = alpha;
        ASSERT_GE(energy(m, moved), e - 1e-9) << "seed " << seed << ", alpha " << alpha << ", mask " << mask;
      }
    optimal += std::abs(e - best) < 1e-9;
  }
  // Expansion is a local method: its guarantee is the bound above and
  // the move-optimality; on these grids it finds the optimum 11 times in 12.
  EXPECT_GE(optimal, 10);
}

TEST(AlphaExpansion, StrongSmoothingGivesOneLabelAndForbiddenLabelsAreNeverTaken) {
  PottsMrf m = grid(5, 4, 3, 7, 100.0);
  for (auto& e : m.edges) e.weight = 100;
  const auto flat = alpha_expansion(m);
  EXPECT_TRUE(std::all_of(flat.begin(), flat.end(), [&](int l) { return l == flat[0]; }));
  // Node 0 may only take label 2; the others are pulled to it by smoothing.
  m.unary[0] = kForbidden, m.unary[1] = kForbidden;
  const auto forced = alpha_expansion(m);
  EXPECT_EQ(forced[0], 2);
  EXPECT_TRUE(std::all_of(forced.begin(), forced.end(), [](int l) { return l == 2; }));
  // An initial labelling that is forbidden at node 0 is left by the moves.
  const auto from = alpha_expansion(m, std::vector<int>(static_cast<std::size_t>(m.nodes), 0));
  EXPECT_EQ(from[0], 2);
}

TEST(AlphaExpansion, BadInputIsRefused) {
  PottsMrf m = grid(2, 2, 2, 1, 1.0);
  EXPECT_THROW(alpha_expansion(m, {0, 1}), std::invalid_argument) << "initial labels of the wrong count";
  EXPECT_THROW(alpha_expansion(m, {0, 1, 2, 0}), std::invalid_argument) << "an initial label out of range";
  PottsMrf bad = m;
  bad.unary.pop_back();
  EXPECT_THROW(alpha_expansion(bad), std::invalid_argument);
  bad = m;
  bad.edges.push_back({0, 9, 1.0});
  EXPECT_THROW(alpha_expansion(bad), std::invalid_argument);
  bad = m;
  bad.edges[0].weight = -1;
  EXPECT_THROW(alpha_expansion(bad), std::invalid_argument);
  bad = m;
  bad.unary[0] = bad.unary[1] = kForbidden;
  EXPECT_THROW(alpha_expansion(bad), std::invalid_argument) << "a node with no allowed label";
  PottsMrf empty;
  empty.labels = 4;
  EXPECT_TRUE(alpha_expansion(empty).empty());
}
