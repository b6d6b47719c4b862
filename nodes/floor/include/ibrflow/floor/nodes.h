// ibr.geometry.floor (thesis App. A): the floor plane found in the points,
// and samples on it for the superpixels that show it.
#pragma once

#include "ibrflow/floor/floor.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/strokes.h"

namespace ibrflow::floor {

struct FloorParams {
  bool enabled = true;  // false: samples pass unchanged (floor.found false)
  FloorOptions plane;
  LabelOptions labels;
  int components = 3;              // Gaussians per appearance model
  int samples_per_superpixel = 9;  // samples on the plane per floor superpixel
  int keep_real = 3;               // a floor superpixel with this many real samples keeps them instead (0: never)
  std::string scribbles;           // optional JSON of strokes per view
};

const ParamTable<FloorParams>& param_table();
void register_floor_nodes(Registry& registry);

// The scribbles' labels: a strokes file (ibrflow/strokes.h) the editor
// draws over the node's input 'scene'.
inline const std::vector<std::string> kScribbleLabels = {"floor", "other"};

// What each superpixel of the view is held to (1 floor, 0 other, -1 none):
// the superpixels under its strokes, consecutive points joined, 3 px wide;
// a later stroke wins.
std::vector<int> scribbled_superpixels(const std::vector<Stroke>& strokes, const data::SuperpixelView& view);
// The same from a file's JSON; throws NodeError naming `where` and the field.
std::vector<int> read_scribbles(const json& file, const std::string& where, const data::SuperpixelView& view);

}  // namespace ibrflow::floor
