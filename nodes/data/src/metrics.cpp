#include "ibrflow/data/metrics.h"

#include "artifact_json.h"

namespace ibrflow::data {

using detail::describe;

void Metrics::set(const std::string& name, double v) {
  for (auto& [n, x] : values)
    if (n == name) {
      x = v;
      return;
    }
  values.emplace_back(name, v);
}

std::optional<double> Metrics::get(const std::string& name) const {
  for (const auto& [n, x] : values)
    if (n == name) return x;
  return std::nullopt;
}

MetricsTable& Metrics::table(const std::string& name) {
  for (auto& [n, t] : tables)
    if (n == name) return t;
  tables.emplace_back(name, MetricsTable{});
  return tables.back().second;
}

const MetricsTable* Metrics::find_table(const std::string& name) const {
  for (const auto& [n, t] : tables)
    if (n == name) return &t;
  return nullptr;
}

namespace {

constexpr const char* kMetricsFile = "metrics.json";
constexpr const char* kValueFile = "value.json";

bool valid_cell(const json& c) { return c.is_number() || c.is_string() || c.is_boolean() || c.is_null(); }

// Non-finite floats inside a JSON value would be written as null.
void expect_finite_json(const json& v, const fs::path& dir, const std::string& what) {
  if (v.is_number_float()) detail::expect_finite(v.get<double>(), dir, what);
  if (v.is_structured())
    for (const auto& [k, x] : v.items()) expect_finite_json(x, dir, what + "/" + k);
}

}  // namespace

void write_metrics(ArtifactWriter& out, const Metrics& m) {
  if (out.type() != DataType::Metrics)
    throw DataError(describe(out.dir()) + " is a " + std::string(to_string(out.type())) + " output, not metrics");
  json values = json::object();
  for (const auto& [n, v] : m.values) {
    detail::expect_finite(v, out.dir(), "metric '" + n + "'");
    values[n] = v;
  }
  json tables = json::object();
  for (const auto& [n, t] : m.tables) {
    json rows = json::array();
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const std::string what = "table '" + n + "' row " + std::to_string(r);
      if (t.rows[r].size() != t.columns.size())
        throw DataError(describe(out.dir()) + ": " + what + " has " + std::to_string(t.rows[r].size()) + " cells for " +
                        std::to_string(t.columns.size()) + " columns");
      json row = json::array();
      for (const auto& c : t.rows[r]) {
        if (!valid_cell(c)) throw DataError(describe(out.dir()) + ": " + what + " holds a non-scalar cell " + c.dump());
        expect_finite_json(c, out.dir(), what);
        row.push_back(c);
      }
      rows.push_back(std::move(row));
    }
    tables[n] = json{{"columns", t.columns}, {"rows", std::move(rows)}};
  }
  out.write_json(kMetricsFile, json{{"values", values}, {"tables", tables}});
}

Metrics read_metrics(const Artifact& a) {
  detail::expect_type(a, DataType::Metrics);
  const json j = detail::read_json(a, kMetricsFile);
  const std::string where = describe(a.dir()) + ": file '" + kMetricsFile + "'";
  if (!j.is_object() || !j.contains("values") || !j["values"].is_object())
    throw DataError(where + ": missing 'values' object");
  Metrics m;
  for (const auto& [n, v] : j["values"].items()) {
    if (!v.is_number()) throw DataError(where + ": value '" + n + "' is not a number: " + v.dump());
    m.values.emplace_back(n, v.get<double>());
  }
  if (!j.contains("tables")) return m;
  if (!j["tables"].is_object()) throw DataError(where + ": 'tables' must be an object");
  for (const auto& [n, t] : j["tables"].items()) {
    const std::string tw = where + ": table '" + n + "'";
    if (!t.is_object() || !t.contains("columns") || !t["columns"].is_array() || !t.contains("rows") ||
        !t["rows"].is_array())
      throw DataError(tw + " needs 'columns' and 'rows' arrays");
    MetricsTable tab;
    for (const auto& c : t["columns"]) {
      if (!c.is_string()) throw DataError(tw + ": column name " + c.dump() + " is not a string");
      tab.columns.push_back(c.get<std::string>());
    }
    for (const auto& r : t["rows"]) {
      if (!r.is_array() || r.size() != tab.columns.size())
        throw DataError(tw + ": row " + r.dump() + " does not have " + std::to_string(tab.columns.size()) + " cells");
      tab.rows.emplace_back(r.begin(), r.end());
    }
    m.tables.emplace_back(n, std::move(tab));
  }
  return m;
}

void write_value(ArtifactWriter& out, const json& value) {
  if (out.type() != DataType::Value)
    throw DataError(describe(out.dir()) + " is a " + std::string(to_string(out.type())) + " output, not a value");
  expect_finite_json(value, out.dir(), "value");
  out.write_json(kValueFile, json{{"value", value}});
}

json read_value(const Artifact& a) {
  detail::expect_type(a, DataType::Value);
  const json j = detail::read_json(a, kValueFile);
  if (!j.is_object() || !j.contains("value"))
    throw DataError(describe(a.dir()) + ": file '" + kValueFile + "' has no 'value' field");
  return j["value"];
}

double read_number(const Artifact& a) {
  const json v = read_value(a);
  if (!v.is_number())
    throw DataError(describe(a.dir()) + ": file '" + kValueFile + "' holds " + v.dump() + ", not a number");
  return v.get<double>();
}

}  // namespace ibrflow::data
