// Writing a Scene back out in other tools' forms: COLMAP text and binary,
// Bundler v0.3 and NeRF transforms.json. Cameras are pinhole (the scene is
// undistorted); image names are the cameras' `name`, so a scene imported
// from a folder can be exported beside that folder's images.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/scene_import/bundler.h"
#include "ibrflow/scene_import/colmap.h"

#include <filesystem>

namespace ibrflow::scene_import {

// The scene mapped back to the user's frame (to_internal undone), so an
// export lands where the user's other data is.
data::Scene to_user_frame(data::Scene scene);

// One PINHOLE camera per view; points keep their tracks as POINTS2D entries.
ColmapModel colmap_from_scene(const data::Scene& scene);
// Bundler has one focal and the principal point at the image centre: throws
// data::DataError naming the camera when the scene does not fit that.
BundlerModel bundler_from_scene(const data::Scene& scene);

// `user_frame`: undo the import normalisation first.
void export_colmap_text(const data::Scene& scene, const std::filesystem::path& dir, bool user_frame = true);
void export_colmap_binary(const data::Scene& scene, const std::filesystem::path& dir, bool user_frame = true);
void export_bundler(const data::Scene& scene, const std::filesystem::path& dir, bool user_frame = true);
// `file` is the transforms.json to write; fl_x, fl_y, cx, cy, w, h per frame.
void export_nerf(const data::Scene& scene, const std::filesystem::path& file, bool user_frame = true);

}  // namespace ibrflow::scene_import
