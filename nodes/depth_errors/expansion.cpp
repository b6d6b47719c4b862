#include "ibrflow/depth_errors/expansion.h"

#include <maxflow.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::depth_errors {
namespace {

using Graph = maxflow::Graph_DDD;

void check(const PottsMrf& m, const std::vector<int>& initial) {
  if (m.nodes < 0 || m.labels < 1) throw std::invalid_argument("mrf: needs nodes >= 0 and labels >= 1");
  if (m.unary.size() != static_cast<std::size_t>(m.nodes) * static_cast<std::size_t>(m.labels))
    throw std::invalid_argument("mrf: " + std::to_string(m.unary.size()) + " unary costs for " +
                                std::to_string(m.nodes) + " nodes x " + std::to_string(m.labels) + " labels");
  for (const auto& e : m.edges) {
    if (e.a < 0 || e.b < 0 || e.a >= m.nodes || e.b >= m.nodes || e.a == e.b)
      throw std::invalid_argument("mrf: edge (" + std::to_string(e.a) + ", " + std::to_string(e.b) +
                                  ") is not between two of the " + std::to_string(m.nodes) + " nodes");
    if (!(e.weight >= 0) || !std::isfinite(e.weight))
      throw std::invalid_argument("mrf: edge weight " + std::to_string(e.weight) + " is not finite and >= 0");
  }
  for (int n = 0; n < m.nodes; ++n) {
    bool any = false;
    for (int l = 0; l < m.labels; ++l) {
      const double u = m.unary[static_cast<std::size_t>(n) * m.labels + l];
      if (std::isnan(u)) throw std::invalid_argument("mrf: unary cost of node " + std::to_string(n) + " is NaN");
      any |= u < kForbidden;
    }
    if (!any) throw std::invalid_argument("mrf: node " + std::to_string(n) + " has every label forbidden");
  }
  if (!initial.empty()) {
    if (initial.size() != static_cast<std::size_t>(m.nodes))
      throw std::invalid_argument("mrf: " + std::to_string(initial.size()) + " initial labels for " +
                                  std::to_string(m.nodes) + " nodes");
    for (int l : initial)
      if (l < 0 || l >= m.labels) throw std::invalid_argument("mrf: initial label " + std::to_string(l));
  }
}

// A forbidden label costs this much in a cut: large against any real
// energy, small enough that sums of a few stay exact in double.
double capped(double u) { return u >= kForbidden ? kForbidden : u; }

// x = 0 (source side) keeps the node's label, x = 1 (sink side) takes
// alpha. A cost c on x = 1 goes on the source t-link, on x = 0 on the sink's.
void add_unary(Graph& g, int n, double e0, double e1) {
  if (e1 >= e0)
    g.add_tweights(n, e1 - e0, 0);
  else
    g.add_tweights(n, 0, e0 - e1);
}

// One expansion: returns the labels after the optimal move.
std::vector<int> expand(const PottsMrf& m, const std::vector<int>& labels, int alpha) {
  Graph g(m.nodes, static_cast<int>(m.edges.size()));
  g.add_node(m.nodes);
  const auto U = [&](int n, int l) { return capped(m.unary[static_cast<std::size_t>(n) * m.labels + l]); };
  for (int n = 0; n < m.nodes; ++n) add_unary(g, n, U(n, labels[static_cast<std::size_t>(n)]), U(n, alpha));
  for (const auto& e : m.edges) {
    const int lp = labels[static_cast<std::size_t>(e.a)], lq = labels[static_cast<std::size_t>(e.b)];
    const double w = e.weight;
    // E(xp, xq) = A + (C - A) xp + (D - C) xq + (B + C - A - D) (1 - xp) xq
    const double A = lp != lq ? w : 0, B = lp != alpha ? w : 0, C = alpha != lq ? w : 0, D = 0;
    add_unary(g, e.a, 0, C - A);
    add_unary(g, e.b, 0, D - C);
    const double k = B + C - A - D;  // >= 0: Potts is a metric
    if (k > 0) g.add_edge(e.a, e.b, k, 0);
  }
  g.maxflow();
  std::vector<int> out = labels;
  for (int n = 0; n < m.nodes; ++n)
    if (g.what_segment(n) == Graph::SINK) out[static_cast<std::size_t>(n)] = alpha;
  return out;
}

}  // namespace

double energy(const PottsMrf& m, const std::vector<int>& labels) {
  double e = 0;
  for (int n = 0; n < m.nodes; ++n)
    e += capped(m.unary[static_cast<std::size_t>(n) * m.labels + labels[static_cast<std::size_t>(n)]]);
  for (const auto& ed : m.edges)
    if (labels[static_cast<std::size_t>(ed.a)] != labels[static_cast<std::size_t>(ed.b)]) e += ed.weight;
  return e;
}

std::vector<int> alpha_expansion(const PottsMrf& m, std::vector<int> labels, int max_cycles, ExpansionStats* stats) {
  check(m, labels);
  if (labels.empty()) {
    labels.assign(static_cast<std::size_t>(m.nodes), 0);
    for (int n = 0; n < m.nodes; ++n)
      for (int l = 1; l < m.labels; ++l)
        if (m.unary[static_cast<std::size_t>(n) * m.labels + l] <
            m.unary[static_cast<std::size_t>(n) * m.labels + labels[static_cast<std::size_t>(n)]])
          labels[static_cast<std::size_t>(n)] = l;
  }
  ExpansionStats s;
  double e = energy(m, labels);
  s.initial_energy = e;
  for (int cycle = 0; cycle < max_cycles; ++cycle) {
    ++s.cycles;
    bool lowered = false;
    for (int alpha = 0; alpha < m.labels; ++alpha) {
      std::vector<int> next = expand(m, labels, alpha);
      const double en = energy(m, next);
      // Relative slack: a cut equal up to rounding is no progress.
      if (en < e - 1e-12 * (1 + std::abs(e))) {
        labels = std::move(next), e = en, lowered = true;
        ++s.moves;
      }
    }
    if (!lowered) break;
  }
  s.final_energy = e;
  if (stats) *stats = s;
  return labels;
}

}  // namespace ibrflow::depth_errors
