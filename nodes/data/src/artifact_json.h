// Helpers shared by the readers of this library: every error names the
// artifact folder and the file, so a user can open what is wrong.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"
#include "ibrflow/data/npy.h"

#include <memory>
#include <string>

namespace ibrflow::data::detail {

// "artifact '/cache/.../outputs/images'"
std::string describe(const fs::path& dir);
// Throws DataError unless the artifact holds `t`.
void expect_type(const Artifact& a, DataType t);
// Parses a JSON file the manifest lists; throws DataError naming it.
json read_json(const Artifact& a, const std::string& rel);
// The same, parsed once per content (the manifest's hash) for the process:
// per-view readers look a view up in an index of every view, and reading it
// again per view made reading N views cost N^2 (1,000 views: 2,000 parses
// of a 200 KB index in ibr.depth.samples).
std::shared_ptr<const json> read_json_shared(const Artifact& a, const std::string& rel);
// Throws DataError for NaN or infinity, which JSON cannot hold.
void expect_finite(double v, const fs::path& dir, const std::string& what);

// "0003.labels.npy": the per-view file name of view i.
std::string view_file(std::size_t i, const char* suffix);
bool is_int_valued(double v, double lo, double hi);
// JSON fields of index files; each throws DataError naming `where` and the key.
const json& field(const json& j, const char* key, const std::string& where);
int int_field(const json& j, const char* key, int lo, int hi, const std::string& where);
std::string string_field(const json& j, const char* key, const std::string& where);
const json& index_views(const json& index, const std::string& where);
// A .npy file the manifest lists.
NpyArray read_listed_npy(const Artifact& a, const std::string& rel);

}  // namespace ibrflow::data::detail
