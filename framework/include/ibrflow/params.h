// Typed node parameters: declaration (ParamSpec) and checked values.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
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
  // Path (or path-list) params whose file names other files (an OBJ its
  // MTL, the MTL its textures): returns them, resolved, so their content goes
  // into the cache key too. Only what the file names, never its whole folder
  // (a mesh in /tmp or /etc must not hash every neighbour).
  using References = std::function<std::vector<std::filesystem::path>(const std::filesystem::path& file)>;
  References references;
  // String params holding ';'-separated input files (resolved like path
  // params): each file's content goes into the cache key.
  bool path_list = false;
  // False for params that do not change results (e.g. verbosity, thread
  // count): they are left out of the cache key.
  bool invalidates = true;
  // Presentation, as Meshroom's descriptors have it: a label for people
  // (empty: the name), the step of a slider or spin box (0: the widget's
  // own), a group the inspector folds together, and advanced params shown
  // only on request.
  std::string label;
  double step = 0;
  std::string group;
  bool advanced = false;
  // Meaningful only when param `enabled_if_param` has one of
  // `enabled_if_values` (the Beta prior's shapes when prior = beta); the value
  // is still validated and keyed, a UI greys it out otherwise.
  std::string enabled_if_param;
  std::vector<json> enabled_if_values;
  // Path params naming a file of strokes (ibrflow/strokes.h) drawn over
  // the images of input `strokes_over`, each labelled one of
  // `stroke_labels`: a UI offers to draw them on those images.
  std::string strokes_over;
  std::vector<std::string> stroke_labels;
};

// Whether `spec` applies given the node's resolved `params` (enabled_if).
bool param_enabled(const ParamSpec& spec, const json& params);

// Checks `value` against `spec`; returns an error message naming the
// parameter, or nullopt when valid. Ints are accepted for Float params.
std::optional<std::string> check_param(const ParamSpec& spec, const json& value);

// Canonical JSON of a param value for hashing (floats printed exactly).
std::string canonical_param(const ParamSpec& spec, const json& value);

}  // namespace ibrflow
