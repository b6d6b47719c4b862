#include "artifact_json.h"

#include "ibrflow/fsutil.h"

#include <cmath>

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

void expect_finite(double v, const fs::path& dir, const std::string& what) {
  if (!std::isfinite(v))
    throw DataError(describe(dir) + ": " + what + " is not finite (" + std::to_string(v) +
                    "); JSON cannot store it");
}

}  // namespace ibrflow::data::detail
