// Typed node parameters: declaration (ParamSpec) and checked values.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace ibrflow {

using json = nlohmann::ordered_json;

enum class ParamKind { Int, Float, Bool, Enum, String, Path, Vec2, Vec3 };

std::string_view to_string(ParamKind k);

struct ParamSpec {
  std::string name;
  ParamKind kind = ParamKind::Float;
  json default_value;
  std::optional<double> min;  // inclusive; applies to every component of vec2/3
  std::optional<double> max;
  std::vector<std::string> choices;  // Enum only
  std::string unit;                  // "px", "deg", "scene units", ...
  std::string doc;                   // one line, shown as tooltip / in `describe`
  // Path params that name an input file or folder: their *content* goes into
  // the cache key, never the path string, so a project can move between
  // machines without recomputing.
  bool path_is_input = true;
  // Path (or path-list) params whose file needs its neighbours (an OBJ with
  // its MTL and textures): the whole folder of the file is hashed.
  bool hash_folder = false;
  // String params holding ';'-separated input files (resolved like path
  // params): each file's content goes into the cache key.
  bool path_list = false;
  // False for params that do not change results (e.g. verbosity, thread
  // count): they are left out of the cache key.
  bool invalidates = true;
};

// Checks `value` against `spec`; returns an error message naming the
// parameter, or nullopt when valid. Ints are accepted for Float params.
std::optional<std::string> check_param(const ParamSpec& spec, const json& value);

// Canonical JSON of a param value for hashing (floats printed exactly).
std::string canonical_param(const ParamSpec& spec, const json& value);

}  // namespace ibrflow
