// Strokes drawn over a node's input images, kept in a JSON file a path
// param names (ParamSpec::strokes_over): the user's hints to a segmentation,
// as scribbles are to GrabCut (Rother et al. 2004) and to the floor MRF's E_p
// (thesis App. A). One format, read by the node and written by the editor:
//   {"views": {"<view name>": [{"label": "<one of the param's labels>",
//                               "points": [[x, y], ...]}, ...]}}
// in the view image's pixels (x right, y down). Keys other than "views" are
// kept when the editor writes the file back.
#pragma once

#include "ibrflow/params.h"

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace ibrflow {

struct Stroke {
  std::string label;
  std::vector<std::array<double, 2>> points;  // at least one
};

struct StrokeFile {
  std::map<std::string, std::vector<Stroke>> views;  // by view name
  json other = json::object();                       // the file's other keys
  // The view's strokes; none for a view the file does not name.
  const std::vector<Stroke>& of(const std::string& view) const;
  std::size_t count() const;
};

// Throws std::invalid_argument naming `where` and the field at fault: a
// label outside `labels` (when not empty), a point that is not two finite
// numbers, a stroke without points.
StrokeFile parse_strokes(const json& j, const std::string& where, const std::vector<std::string>& labels = {});
json to_json(const StrokeFile& f);

// A missing file is an empty set; throws std::invalid_argument naming the
// file for one that cannot be read or parsed.
StrokeFile read_strokes(const std::filesystem::path& file, const std::vector<std::string>& labels = {});
// Atomic: a reader sees the old file or the new, never half of one.
void write_strokes(const std::filesystem::path& file, const StrokeFile& f);

}  // namespace ibrflow
