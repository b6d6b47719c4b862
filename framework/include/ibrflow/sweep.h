// Knob sweeps: the configurations of a graph's "sweeps", and the numbers each
// configuration's exported outputs hold, as a table to plot trade-offs from.
// Generic: numbers are found by the documented on-disk forms of the metrics,
// report and value data types, never by what a node computed.
#pragma once

#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow {

inline constexpr std::size_t kMaxSweepConfigurations = 1000;

struct SweepConfig {
  std::size_t index = 0;
  json values = json::object();  // sweep name -> value, in sweep order
};

// The cartesian product of the sweeps' values. The first sweep varies slowest
// (nested loops in sweep order), so listing upstream knobs first makes
// consecutive configurations share the most cache entries. Throws
// std::invalid_argument naming a sweep without values, or giving the product
// when it exceeds `max`.
std::vector<SweepConfig> sweep_configurations(const std::vector<GraphSweep>& sweeps,
                                              std::size_t max = kMaxSweepConfigurations);

// Sets every swept param or input of `g` to the configuration's value; throws
// std::invalid_argument naming the sweep, its target and the value.
void apply_configuration(Graph& g, const Registry& reg, const std::vector<GraphSweep>& sweeps, const SweepConfig& c);

// Splits "1,2.5,[1,2],\"a,b\"" at the commas outside brackets, braces and
// quotes; an empty text has no values.
std::vector<std::string> split_sweep_values(const std::string& text);

struct ExportedPort {
  std::string node;
  std::string port;
  std::filesystem::path dir;  // an artifact folder with manifest.json
};

// Every number the ports hold, by data type (other types hold none):
//   metrics  metrics.json "values"          -> "<node>.<name>"
//   report   numbers nested under report.json "methods" -> "<node>.methods.<NAME>.<field>..."
//   value    numbers in value.json "value"  -> "<node>.<port>" or "<node>.<port>.<key>..."
// Objects are flattened with '.', arrays and non-numbers skipped. Throws
// std::runtime_error naming a file that cannot be read as JSON.
json collect_numbers(const std::vector<ExportedPort>& ports);

struct SweepRow {
  SweepConfig config;
  bool ok = false;
  double wall_s = 0;
  json numbers = json::object();  // from collect_numbers
};

// Mean, sample standard deviation (0 for fewer than 2 values), count and
// range of some values; all 0 for none.
struct Spread {
  double mean = 0, std = 0, min = 0, max = 0;
  std::size_t n = 0;
};
Spread spread_of(const std::vector<double>& v);

// Every number over the ok configurations: {"<name>": {"mean", "std", "n",
// "min", "max"}}, std the sample standard deviation (0 when n = 1). A sweep
// over seeds gives each figure as mean +- std over the seeds.
json sweep_summary(const std::vector<SweepRow>& rows);

// sweep.csv: index, one column per sweep, ok, wall_s, then every number name
// in first-seen order; a configuration without that number leaves the cell
// empty. Cells are quoted as RFC 4180 asks.
std::string sweep_csv(const std::vector<GraphSweep>& sweeps, const std::vector<SweepRow>& rows);

}  // namespace ibrflow
