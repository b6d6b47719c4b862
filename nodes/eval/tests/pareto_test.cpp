#include "ibrflow/eval/pareto.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using ibrflow::eval::pareto_front;
using ibrflow::eval::ParetoPoint;

TEST(Pareto, KnownSet) {
  // cost (ms), quality (dB): B is slower and worse than A; D is fastest; C best.
  const std::vector<ParetoPoint> p = {{10, 30}, {12, 29}, {20, 33}, {5, 25}, {20, 31}};
  EXPECT_EQ(pareto_front(p), (std::vector<bool>{true, false, true, true, false}));
}

TEST(Pareto, EqualPointsBothStayAndTiesInOneCoordinateDominate) {
  EXPECT_EQ(pareto_front({{10, 30}, {10, 30}}), (std::vector<bool>{true, true}));
  // Same time, better quality dominates; same quality, lower time dominates.
  EXPECT_EQ(pareto_front({{10, 30}, {10, 31}}), (std::vector<bool>{false, true}));
  EXPECT_EQ(pareto_front({{9, 30}, {10, 30}}), (std::vector<bool>{true, false}));
}

TEST(Pareto, EmptySingleAndNonFinite) {
  EXPECT_TRUE(pareto_front({}).empty());
  EXPECT_EQ(pareto_front({{3, 4}}), (std::vector<bool>{true}));
  const double inf = std::numeric_limits<double>::infinity();
  // A NaN time is never on the front and never removes another point from it.
  EXPECT_EQ(pareto_front({{NAN, 100}, {10, 30}, {1, inf}}), (std::vector<bool>{false, true, false}));
}
