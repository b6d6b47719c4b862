// ibr.geometry.floor (thesis App. A): the floor plane found in the points,
// and samples on it for the superpixels that show it.
#pragma once

#include "ibrflow/floor/floor.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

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

// Scribbles file: {"views": {"<camera name>": [{"label": "floor" | "other",
// "points": [[x, y], ...]}, ...]}} in the view's pixels; consecutive points
// are joined. Per view, what each superpixel is held to (-1: none). Throws
// NodeError naming the file and field on bad content.
std::vector<int> read_scribbles(const json& file, const std::string& where, const data::SuperpixelView& view);

}  // namespace ibrflow::floor
