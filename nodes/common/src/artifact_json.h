// Helpers shared by the readers of this library: every error names the
// artifact folder and the file, so a user can open what is wrong.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"

#include <string>

namespace ibrflow::data::detail {

// "artifact '/cache/.../outputs/images'"
std::string describe(const fs::path& dir);
// Throws DataError unless the artifact holds `t`.
void expect_type(const Artifact& a, DataType t);
// Parses a JSON file the manifest lists; throws DataError naming it.
json read_json(const Artifact& a, const std::string& rel);
// Throws DataError for NaN or infinity, which JSON cannot hold.
void expect_finite(double v, const fs::path& dir, const std::string& what);

}  // namespace ibrflow::data::detail
