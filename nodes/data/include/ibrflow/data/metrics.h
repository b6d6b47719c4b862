// The on-disk forms of Metrics and Value artifacts.
//
// metrics.json: {"values": {"<name>": <number>, ...},
//                "tables": {"<name>": {"columns": [...], "rows": [[...], ...]}}}
// value.json:   {"value": <any JSON>}
// JSON has no NaN or infinity, so writers refuse non-finite numbers instead of
// letting them turn into null.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ibrflow::data {

struct MetricsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<json>> rows;  // cells: number, string, bool or null
};

struct Metrics {
  std::vector<std::pair<std::string, double>> values;        // in insertion order
  std::vector<std::pair<std::string, MetricsTable>> tables;  // in insertion order

  void set(const std::string& name, double v);  // replaces an existing value
  std::optional<double> get(const std::string& name) const;
  MetricsTable& table(const std::string& name);  // created empty when new
  const MetricsTable* find_table(const std::string& name) const;
};

void write_metrics(ArtifactWriter& out, const Metrics& m);
Metrics read_metrics(const Artifact& a);

void write_value(ArtifactWriter& out, const json& value);
json read_value(const Artifact& a);
// The value as a number; DataError when it holds anything else.
double read_number(const Artifact& a);

}  // namespace ibrflow::data
