// Meshes and point clouds from other tools through Assimp (PLY, OBJ, OFF,
// glTF, ...): node transforms applied, polygons triangulated, shared
// vertices merged. Coordinates arrive as Assimp's float.
#pragma once

#include "ibrflow/data/scene.h"

#include <filesystem>
#include <vector>

namespace ibrflow::scene_import {

// All triangles of all meshes in the file; throws data::DataError naming the
// file when Assimp cannot read it or it holds no triangles.
data::TriMesh read_mesh(const std::filesystem::path& file);
// Every vertex of every mesh, with its colour when the file has one (else
// grey); no tracks. Throws data::DataError naming the file.
std::vector<data::ScenePoint> read_point_cloud(const std::filesystem::path& file);

}  // namespace ibrflow::scene_import
