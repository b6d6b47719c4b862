#include "ibrflow/view.h"

namespace ibrflow {

std::array<double, 3> ViewCamera::centre() const {
  std::array<double, 3> c{};
  for (int i = 0; i < 3; ++i) c[i] = -(R[0 * 3 + i] * t[0] + R[1 * 3 + i] * t[1] + R[2 * 3 + i] * t[2]);
  return c;
}

}  // namespace ibrflow
