// ibr.scene.assets: a SceneModel from mesh files (a textured scene mesh and
// car meshes placed on its ground) and the camera path through it, for the
// render / MVS / output pipeline of ibr.scene.synthetic (generate.h).
//
// World frame: Z up. Files with up_axis "y" (OBJ from TORCS, glTF) are
// rotated (x, y, z) -> (x, -z, y) on load; every position param is in the
// resulting Z-up frame.
#pragma once

#include "ibrflow/scene_synthetic/model.h"
#include "ibrflow/scene_synthetic/street.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::scene_assets {

enum class Role { kScene, kCar };

// Loads one mesh file with Assimp (triangulated, identical vertices joined)
// and its diffuse textures (OpenCV, relative to the model). Material ids:
// scene faces whose normal is within ~45 deg of up are ground, others
// facade; car faces of a material named like glass/window, or whose texture
// luma at the face's uv centroid is < min(0.25, half the mesh's median face
// luma) (untextured: Kd luma < 0.25), are windows, the rest paint.
// Texture alpha cuts scene surfaces out (tree billboards) but not cars:
// TORCS car skins keep their reflection mask in alpha.
// Throws NodeError naming the file (unreadable mesh) or the material and
// file (missing texture).
scene_synthetic::SceneModel load_mesh(const std::filesystem::path& file, Role role, bool y_up);

// Appends `src` to `dst`, its vertices moved by `xf`.
void append(scene_synthetic::SceneModel& dst, const scene_synthetic::SceneModel& src, const Eigen::Affine3d& xf);

// Axis-aligned bounds of all vertices.
Eigen::AlignedBox3d bounds(const scene_synthetic::SceneModel& m);

// Height of the highest up-facing (|n_z| > 0.5) ground or facade triangle
// under (x, y); nullopt when there is none. Brute force: a few calls per run.
std::optional<double> ground_height(const scene_synthetic::SceneModel& m, double x, double y);

struct PathSpec {
  Eigen::Vector3d start{575, 41.5, 0}, end{603, 47.9, 0};
  Eigen::Vector3d look_dir{0.22, -0.97, 0.0};
  double height = 1.7;  // above the ground when > 0; 0: path z as given
  double fov_deg = 75;  // diagonal
  int views = 16, heldout_every = 8, width = 512, height_px = 384;
  std::uint32_t seed = 1;  // hand-held jitter
  bool raycast_ground = true;
  double ground = 0;  // used when !raycast_ground
};

// Cameras from start to end looking along look_dir with hand-held jitter;
// split as in ibr.scene.synthetic (scene_synthetic::heldout_offset).
std::vector<scene_synthetic::PathView> camera_path(const PathSpec& p, const scene_synthetic::SceneModel& scene);

// Centre offsets along the row of cars of these lengths, the row centred on
// 0: neighbours `spacing` apart, or further when their lengths need it so
// that at least `gap` stays free between them (long cars never interpenetrate).
// Lengths < 0 or non-finite, or a negative gap, throw std::invalid_argument.
std::vector<double> row_offsets(const std::vector<double>& lengths, double spacing, double gap);

// Ground z under (x, y) by ray cast or the fixed value; NodeError when the
// ray finds nothing.
double ground_at(const PathSpec& p, const scene_synthetic::SceneModel& scene, double x, double y);

}  // namespace ibrflow::scene_assets
