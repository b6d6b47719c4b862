// A detection's box and class, checked to within `tol` px per side.
#pragma once

#include "ibrflow/data/objects.h"

#include <gtest/gtest.h>

#include <string>

namespace ibrflow::test {

inline void expect_box(const data::Detection& d, data::Box b, const std::string& cls, double tol = 0.05) {
  EXPECT_NEAR(d.box.x0, b.x0, tol);
  EXPECT_NEAR(d.box.y0, b.y0, tol);
  EXPECT_NEAR(d.box.x1, b.x1, tol);
  EXPECT_NEAR(d.box.y1, b.y1, tol);
  EXPECT_EQ(d.cls, cls);
}

}  // namespace ibrflow::test
