// The shared order statistics: the two medians differ only for even counts.
#include "ibrflow/data/stats.h"

#include <gtest/gtest.h>

using namespace ibrflow::data;

TEST(Stats, MedianAndUpperMedian) {
  EXPECT_EQ(median({}), 0.0);
  EXPECT_EQ(upper_median({}), 0.0);
  EXPECT_EQ(median({3, 1, 2}), 2.0);
  EXPECT_EQ(upper_median({3, 1, 2}), 2.0);
  EXPECT_EQ(median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(upper_median({4, 1, 3, 2}), 3.0);
  EXPECT_EQ(median({-1e300, 1e300}), 0.0);
  EXPECT_EQ(median({1e300, 1e300}), 1e300);  // coordinates far from the origin stay finite
  EXPECT_EQ(median({7}), 7.0);
}
