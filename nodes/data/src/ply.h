// Binary little-endian PLY in the fixed layouts the scene form uses. General
// PLY files from other tools are read by the importers (Assimp), not here.
#pragma once

#include "ibrflow/data/scene.h"

#include <filesystem>
#include <vector>

namespace ibrflow::data {

void write_points_ply(const std::filesystem::path& file, const std::vector<ScenePoint>& points);
// Tracks are left empty (they live in tracks.npy).
std::vector<ScenePoint> read_points_ply(const std::filesystem::path& file);

}  // namespace ibrflow::data
