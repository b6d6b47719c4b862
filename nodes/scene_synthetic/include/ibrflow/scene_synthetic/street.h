// The procedural street of ibr.scene.synthetic: a fronto-parallel brick
// facade, a slanted stone facade, a fluted pillar, a road with a pavement, a
// bush of random leaves and a car with reflective paint and windows, seen by
// a camera walking along the street (like a person photographing it).
//
// Everything is a function of the spec; layout (metres, Z up, X along the
// street, facades towards +Y):
//   facade A   plane y = 9, x in [-16, 3], z in [0, 11]   brick, window grid
//   facade B   from (3, 9) to (14, 3.5), z in [0, 8]      stone, ~27 deg to A
//   pillar     axis (-2.6, 7.6), radius 0.35, z in [0, 6.5]
//   car        centre (0.6, 4.4), 4.2 x 1.8 m, body z 0.25..1.0, cabin to 1.5
//   bush       centre (6.2, 5.6, 1.8), ~2.6 x 2 x 2.8 m, on a trunk
//   cameras    x in [-6, 6], y ~ -2.5, z ~ 1.6, looking at the facades
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/scene_synthetic/model.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ibrflow::scene_synthetic {

struct StreetSpec {
  std::uint32_t seed = 1;
  int views = 16;         // along the path, [kMinViews, kMaxViews]
  int heldout_every = 8;  // view i is held out when i % k == heldout_offset()
  int width = 512, height = 384;
  int texture_scale = 0;  // texels per metre of the facades; 0 picks from the image size
  // Held-out cameras back away from the point they look at, to this multiple
  // of their distance on the path: novel views off the capture (1 = on it).
  double heldout_distance = 1.0;
};
inline constexpr double kMaxHeldoutDistance = 4.0;
inline constexpr int kMinViews = 10, kMaxViews = 30;
inline constexpr int kMinSize = 16, kMaxSize = 4096;

// k / 2, or the middle of the path when that is shorter: inside the path,
// and at least one view is always held out.
int heldout_offset(const StreetSpec& s);

// Throws NodeError naming the param when out of range.
void check_street_spec(const StreetSpec& s);

struct PathView {
  data::Camera camera;  // name "view_NN" (index along the path), image unset
  int index = 0;        // along the path
  bool heldout = false;
};

// The camera path: `views` cameras, pinhole, 75 deg diagonal field of view,
// principal point at the image centre.
std::vector<PathView> street_path(const StreetSpec& s);

// Path view k of s (name "view_NN", split by heldout_offset): a pinhole
// camera at C with axes right, down, forward, focal f px, centred principal
// point. Shared with ibr.scene.assets.
PathView path_view(const StreetSpec& s, int k, const Eigen::Vector3d& C, const Eigen::Vector3d& right,
                   const Eigen::Vector3d& down, const Eigen::Vector3d& fwd, double f);

// The geometry, textures and lighting.
SceneModel build_street(const StreetSpec& s);

// Procedural textures (textures.cpp), deterministic from the seed.
Texture brick_facade_texture(std::uint32_t seed, int width, int height, double metres_w, double metres_h);
Texture stone_facade_texture(std::uint32_t seed, int width, int height, double metres_w, double metres_h);
Texture road_texture(std::uint32_t seed, int size, double metres);
Texture pavement_texture(std::uint32_t seed, int size, double metres);
Texture pillar_texture(std::uint32_t seed, int width, int height, double metres_w, double metres_h);

}  // namespace ibrflow::scene_synthetic
