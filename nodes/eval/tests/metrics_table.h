// Columns of a metrics table by name, for the eval tests.
#pragma once

#include "ibrflow/data/metrics.h"

#include <gtest/gtest.h>

#include <string>

namespace ibrflow::test {

// The index of `name` in t's columns; a test failure (and 0) when absent.
inline std::size_t column_index(const data::MetricsTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t.columns.size(); ++i)
    if (t.columns[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

}  // namespace ibrflow::test
