#include "ibrflow/sweep.h"

#include "ibrflow/artifact.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/validate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>

namespace ibrflow {
namespace {

std::string product_text(const std::vector<GraphSweep>& sweeps) {
  std::string s;
  for (const auto& w : sweeps) s += (s.empty() ? "" : " x ") + std::to_string(w.values.size()) + " (" + w.name + ")";
  return s;
}

json read_json_file(const std::filesystem::path& file) {
  try {
    return json::parse(read_file(file));
  } catch (const json::exception& e) {
    throw std::runtime_error("'" + file.string() + "' is not valid JSON: " + e.what());
  }
}

// Numbers only: a bool is not a measurement, and JSON has no NaN to skip.
void flatten_numbers(const json& j, const std::string& prefix, json& out) {
  if (j.is_number()) {
    out[prefix] = j;
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten_numbers(v, prefix + "." + k, out);
  }
}

void collect_port(const ExportedPort& p, json& out) {
  const Artifact a = Artifact::open(p.dir);
  if (a.type() == DataType::Metrics && a.has_file("metrics.json")) {
    const json m = read_json_file(a.file("metrics.json"));
    if (m.contains("values") && m["values"].is_object())
      for (const auto& [k, v] : m["values"].items())
        if (v.is_number()) out[p.node + "." + k] = v;
  } else if (a.type() == DataType::Report && a.has_file("report.json")) {
    const json r = read_json_file(a.file("report.json"));
    if (r.is_object() && r.contains("methods")) flatten_numbers(r["methods"], p.node + ".methods", out);
  } else if (a.type() == DataType::Value && a.has_file("value.json")) {
    const json v = read_json_file(a.file("value.json"));
    if (v.is_object() && v.contains("value")) flatten_numbers(v["value"], p.node + "." + p.port, out);
  }
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_value(const json& v) {
  if (v.is_null()) return "";
  return csv_cell(v.is_string() ? v.get<std::string>() : v.dump());
}

std::string csv_line(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + cells[i];
  return line + "\n";
}

}  // namespace

std::vector<SweepConfig> sweep_configurations(const std::vector<GraphSweep>& sweeps, std::size_t max) {
  if (sweeps.empty()) throw std::invalid_argument("no sweeps: nothing to vary");
  std::size_t total = 1;
  bool over = false;
  for (const auto& s : sweeps) {
    if (s.values.empty()) throw std::invalid_argument("sweep '" + s.name + "' has no values for '" + s.param + "'");
    // Checked before multiplying, so the product never overflows.
    over = over || total > SIZE_MAX / s.values.size();
    if (!over) total *= s.values.size();
  }
  if (over || total > max) {
    const std::string count = over ? "more than " + std::to_string(max) : std::to_string(total);
    throw std::invalid_argument("the sweeps give " + count + " configurations (" + product_text(sweeps) +
                                "); the limit is " + std::to_string(max) + ": sweep fewer values");
  }
  std::vector<SweepConfig> out(total);
  for (std::size_t i = 0; i < total; ++i) {
    out[i].index = i;
    std::size_t rest = i;
    std::vector<const json*> pick(sweeps.size());
    for (std::size_t k = sweeps.size(); k-- > 0;) {  // last sweep varies fastest
      pick[k] = &sweeps[k].values[rest % sweeps[k].values.size()];
      rest /= sweeps[k].values.size();
    }
    for (std::size_t k = 0; k < sweeps.size(); ++k) out[i].values[sweeps[k].name] = *pick[k];
  }
  return out;
}

void apply_configuration(Graph& g, const Registry& reg, const std::vector<GraphSweep>& sweeps, const SweepConfig& c) {
  for (const auto& s : sweeps) {
    if (!c.values.contains(s.name))
      throw std::invalid_argument("configuration " + std::to_string(c.index) + " has no value for sweep '" + s.name +
                                  "'");
    const json& v = c.values[s.name];
    try {
      set_param_value(g, reg, s.param, v);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("sweep '" + s.name + "': value " + v.dump() + " for '" + s.param + "': " + e.what());
    }
  }
}

std::vector<std::string> split_sweep_values(const std::string& text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::string cur;
  int depth = 0;
  bool quoted = false, escaped = false;
  for (char c : text) {
    if (quoted) {
      quoted = escaped || c != '"';
      escaped = !escaped && c == '\\';
    } else if (c == '"') {
      quoted = true;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      out.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  out.push_back(cur);
  return out;
}

json collect_numbers(const std::vector<ExportedPort>& ports) {
  json out = json::object();
  for (const auto& p : ports) collect_port(p, out);
  return out;
}

std::string sweep_csv(const std::vector<GraphSweep>& sweeps, const std::vector<SweepRow>& rows) {
  std::vector<std::string> header{"index"};
  for (const auto& s : sweeps) header.push_back(csv_cell(s.name));
  header.push_back("ok");
  header.push_back("wall_s");
  std::vector<std::string> names;  // number columns, first-seen order
  json seen = json::object();
  for (const auto& r : rows)
    for (const auto& [k, v] : r.numbers.items())
      if (!seen.contains(k)) {
        seen[k] = true;
        names.push_back(k);
      }
  for (const auto& n : names) header.push_back(csv_cell(n));
  std::string csv = csv_line(header);
  for (const auto& r : rows) {
    std::vector<std::string> cells{std::to_string(r.config.index)};
    for (const auto& s : sweeps) cells.push_back(csv_value(r.config.values.value(s.name, json())));
    cells.push_back(r.ok ? "true" : "false");
    cells.push_back(json(r.wall_s).dump());
    for (const auto& n : names) cells.push_back(csv_value(r.numbers.value(n, json())));
    csv += csv_line(cells);
  }
  return csv;
}

Spread spread_of(const std::vector<double>& v) {
  Spread s;
  s.n = v.size();
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  if (v.size() > 1) s.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

json sweep_summary(const std::vector<SweepRow>& rows) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> values;
  for (const auto& r : rows) {
    if (!r.ok) continue;
    for (const auto& [k, v] : r.numbers.items()) {
      if (!v.is_number()) continue;
      auto [it, fresh] = values.try_emplace(k);
      if (fresh) order.push_back(k);
      it->second.push_back(v.get<double>());
    }
  }
  json out = json::object();
  for (const auto& k : order) {
    const Spread sp = spread_of(values[k]);
    out[k] = {{"mean", sp.mean}, {"std", sp.std}, {"n", sp.n}, {"min", sp.min}, {"max", sp.max}};
  }
  return out;
}

}  // namespace ibrflow
