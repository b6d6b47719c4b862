// Helpers shared by the framework tests.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace ibrflow::test {

// A fresh folder under the system temp dir, removed at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return p_; }
  std::filesystem::path operator/(const std::string& s) const { return p_ / s; }

 private:
  std::filesystem::path p_;
};

Registry test_registry();  // the test.* nodes
Graph graph_from(const std::string& json_text, const std::filesystem::path& base = {});

}  // namespace ibrflow::test
