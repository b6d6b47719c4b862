#include "artifact_json.h"

#include "ibrflow/fsutil.h"

#include "ibrflow/data/npy.h"

#include <cmath>
#include <list>
#include <mutex>
#include <cstdio>

namespace ibrflow::data::detail {

std::string describe(const fs::path& dir) { return "artifact '" + dir.string() + "'"; }

void expect_type(const Artifact& a, DataType t) {
  if (a.type() != t)
    throw DataError(describe(a.dir()) + " holds " + std::string(to_string(a.type())) + ", not " +
                    std::string(to_string(t)));
}

json read_json(const Artifact& a, const std::string& rel) {
  if (!a.has_file(rel)) throw DataError(describe(a.dir()) + ": missing file '" + rel + "'");
  const fs::path p = a.dir() / rel;
  std::string text;
  try {
    text = read_file(p);
  } catch (const std::exception& e) {
    throw DataError(describe(a.dir()) + ": missing file '" + rel + "' (" + e.what() + ")");
  }
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw DataError(describe(a.dir()) + ": file '" + rel + "' is not valid JSON: " + e.what());
  }
}

std::shared_ptr<const json> read_json_shared(const Artifact& a, const std::string& rel) {
  const auto f = a.files().find(rel);
  if (f == a.files().end() || f->second.second.empty()) return std::make_shared<const json>(read_json(a, rel));
  // A few recent indexes: a node reads one or two inputs' at a time.
  static std::mutex mu;
  static std::list<std::pair<std::string, std::shared_ptr<const json>>> recent;
  const std::string& sha = f->second.second;
  {
    std::lock_guard lk(mu);
    for (auto it = recent.begin(); it != recent.end(); ++it)
      if (it->first == sha) {
        recent.splice(recent.begin(), recent, it);
        return it->second;
      }
  }
  auto j = std::make_shared<const json>(read_json(a, rel));
  std::lock_guard lk(mu);
  recent.emplace_front(sha, j);
  if (recent.size() > 8) recent.pop_back();
  return j;
}

void expect_finite(double v, const fs::path& dir, const std::string& what) {
  if (!std::isfinite(v))
    throw DataError(describe(dir) + ": " + what + " is not finite (" + std::to_string(v) + "); JSON cannot store it");
}

std::string view_file(std::size_t i, const char* suffix) {
  char b[48];
  std::snprintf(b, sizeof b, "%04zu.%s", i, suffix);
  return b;
}

bool is_int_valued(double v, double lo, double hi) {
  return std::isfinite(v) && v == std::floor(v) && v >= lo && v <= hi;
}

const json& field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw DataError(where + ": missing '" + key + "'");
  return j[key];
}

int int_field(const json& j, const char* key, int lo, int hi, const std::string& where) {
  const json& v = field(j, key, where);
  if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
    throw DataError(where + ": '" + key + "' = " + v.dump() + " is not an integer in [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
  return v.get<int>();
}

std::string string_field(const json& j, const char* key, const std::string& where) {
  const json& v = field(j, key, where);
  if (!v.is_string()) throw DataError(where + ": '" + key + "' is not a string");
  return v.get<std::string>();
}

const json& index_views(const json& index, const std::string& where) {
  const json& v = field(index, "views", where);
  if (!v.is_array()) throw DataError(where + ": 'views' is not an array");
  return v;
}

NpyArray read_listed_npy(const Artifact& a, const std::string& rel) {
  if (!a.has_file(rel)) throw DataError(describe(a.dir()) + ": missing file '" + rel + "'");
  return read_npy(a.dir() / rel);
}

}  // namespace ibrflow::data::detail
