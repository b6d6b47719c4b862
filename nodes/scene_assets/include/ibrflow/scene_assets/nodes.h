// Scenes with ground truth from asset files:
//   ibr.scene.assets  -> scene, heldout, truth   a textured scene mesh + car meshes
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/scene_assets/assets.h"
#include "ibrflow/scene_synthetic/exposure.h"
#include "ibrflow/scene_synthetic/mvs.h"

#include <string>

namespace ibrflow {

void register_scene_assets_nodes(Registry& registry);

namespace scene_assets {
// The node's params. Mesh paths are as written in the graph (resolved by the
// node); the MVS seed is the path's.
struct AssetsParams {
  std::string scene_mesh;
  bool y_up = true;  // the files' up axis is y (TORCS/OBJ exports), else z
  std::string cars;  // ';'-separated
  double car_spacing = 6.0;
  double car_gap = 0.5;     // free space kept between neighbouring cars
  double car_offset = 7.0;  // towards look_dir
  double car_scale = 1.0;
  PathSpec path;
  scene_synthetic::MvsParams mvs;
  bool mesh = true;
  scene_synthetic::ExposureJitter exposure;
};
// Each param bound once to its AssetsParams field.
const ParamTable<AssetsParams>& param_table();
}  // namespace scene_assets

}  // namespace ibrflow
