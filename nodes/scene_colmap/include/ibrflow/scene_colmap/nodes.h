#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <string>

namespace ibrflow::scene_colmap {

// ibr.scene.colmap
void register_scene_colmap_nodes(Registry& r);

// The node's params; the words are COLMAP's own, passed to it as they are.
struct ColmapParams {
  std::string images;  // as written in the graph; the node resolves it
  std::string camera_model = "SIMPLE_RADIAL";
  bool single_camera = true;
  std::string matcher = "auto";  // exhaustive up to 50 photos, else sequential
  int max_image_size = 2000;     // px
  int max_features = 8192;
  std::string colmap = "colmap";  // executable
  int threads = -1;               // all cores
};
// Each param bound once to its ColmapParams field.
const ParamTable<ColmapParams>& param_table();

}  // namespace ibrflow::scene_colmap
