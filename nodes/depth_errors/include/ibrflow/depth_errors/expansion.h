// Multi-label MRF with Potts pairwise terms, minimised by alpha-expansion
// (Boykov, Veksler & Zabih 2001) on the Boykov-Kolmogorov max-flow of
// Debian's libmaxflow. Each move lets every node keep its label or take
// alpha; Potts weights are a metric, so each move is one exact graph cut
// (Kolmogorov & Zabih 2004) and the result is within a factor 2 of the
// optimum. Used for the depth-error labels of thesis 5.2.2 (Eq. 5.4).
#pragma once

#include <vector>

namespace ibrflow::depth_errors {

struct PottsMrf {
  int nodes = 0, labels = 0;
  // unary[n * labels + l]: the cost of node n taking label l; a cost of
  // kForbidden or more rules the label out (thesis Eq. 5.5's infinity).
  std::vector<double> unary;
  struct Edge {
    int a = 0, b = 0;
    double weight = 0;  // paid when a and b take different labels; >= 0
  };
  std::vector<Edge> edges;
};

inline constexpr double kForbidden = 1e12;

// Sum of unary and pairwise costs of `labels` (one per node).
double energy(const PottsMrf& mrf, const std::vector<int>& labels);

struct ExpansionStats {
  double initial_energy = 0, final_energy = 0;
  int cycles = 0;  // full passes over the labels
  int moves = 0;   // expansions that lowered the energy
};

// Labels minimising the energy from `initial` (empty: each node's cheapest
// label), cycling alpha over the labels until a full cycle lowers nothing
// or `max_cycles` pass. Throws std::invalid_argument for sizes that do not
// match, a negative or non-finite weight, an edge off the nodes, or a node
// whose every label is forbidden.
std::vector<int> alpha_expansion(const PottsMrf& mrf, std::vector<int> initial = {}, int max_cycles = 10,
                                 ExpansionStats* stats = nullptr);

}  // namespace ibrflow::depth_errors
