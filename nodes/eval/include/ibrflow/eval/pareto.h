// The speed/quality Pareto front of method runs.
#pragma once

#include <vector>

namespace ibrflow::eval {

struct ParetoPoint {
  double cost = 0;     // lower is better (frame time, ms)
  double quality = 0;  // higher is better (PSNR, dB)
};

// True for each point no other point dominates (cost <= and quality >=, one
// of them strictly). Equal points do not dominate each other, so both stay on
// the front. A point with a non-finite coordinate is never on the front and
// never dominates.
std::vector<bool> pareto_front(const std::vector<ParetoPoint>& points);

}  // namespace ibrflow::eval
