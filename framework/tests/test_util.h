// Helpers shared by the framework tests.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace ibrflow::test {

Registry test_registry();  // the test.* nodes
Graph graph_from(const std::string& json_text, const std::filesystem::path& base = {});

}  // namespace ibrflow::test
