#include "ibrflow/eval/pareto.h"

#include <cmath>

namespace ibrflow::eval {

namespace {

bool finite(const ParetoPoint& p) { return std::isfinite(p.cost) && std::isfinite(p.quality); }

bool dominates(const ParetoPoint& a, const ParetoPoint& b) {
  return a.cost <= b.cost && a.quality >= b.quality && (a.cost < b.cost || a.quality > b.quality);
}

}  // namespace

std::vector<bool> pareto_front(const std::vector<ParetoPoint>& points) {
  std::vector<bool> front(points.size(), false);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!finite(points[i])) continue;
    bool dominated = false;
    for (std::size_t j = 0; j < points.size() && !dominated; ++j)
      dominated = j != i && finite(points[j]) && dominates(points[j], points[i]);
    front[i] = !dominated;
  }
  return front;
}

}  // namespace ibrflow::eval
