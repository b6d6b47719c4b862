// What the renderer draws: textured triangle meshes with a material id and a
// shading model each, the textures, and the lighting. The procedural street
// fills one in code; the assets node (later) fills one from mesh files.
//
// World frame of the procedural street: metres, Z up, X along the street,
// +Y from the cameras towards the facades. Any frame works for the renderer.
#pragma once

#include "ibrflow/data/scene.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ibrflow::scene_synthetic {

// Material ids written per pixel (NNNN.material.png) and per MVS point.
enum Material : std::uint8_t {
  kNone = 0,        // sky / background, no surface
  kFacade = 1,      // building facades (plane, textured)
  kGround = 2,      // road and pavement
  kVegetation = 3,  // leaves and twigs
  kCarPaint = 4,    // car body: view-dependent reflective paint
  kCarWindow = 5,   // car glass: dark, reflective, little texture
  kPillar = 6,      // curved column
  kCarTyre = 7,     // tyres: dark matte rubber
};
inline constexpr int kMaterialCount = 8;
const char* material_name(int id);  // "facade", ...; "unknown" outside the table

// How a surface reflects light; only kDiffuse looks the same from every view.
enum class Shading : std::uint8_t {
  kDiffuse = 0,  // Lambert: texture x vertex colour, lit by sun + sky
  kPaint = 1,    // diffuse base + clear coat mirroring the environment + metal flakes
  kGlass = 2,    // near-black base + Fresnel-weighted reflection of the environment
};

struct Vertex {
  std::array<float, 3> position{};
  std::array<float, 3> normal{0, 0, 1};  // need not face the camera: surfaces are two-sided
  std::array<float, 2> uv{};
  std::array<float, 3> colour{1, 1, 1};  // linear RGB multiplier of the texture
};

struct MeshPart {
  std::string name;
  std::uint8_t material = kNone;
  Shading shading = Shading::kDiffuse;
  int texture = -1;  // index into SceneModel::textures; -1: white
  // Which object the part belongs to (1, 2, ... for placed cars), written
  // per pixel so each object's true mask and box are known; 0: none.
  std::uint16_t instance = 0;
  std::vector<Vertex> vertices;
  std::vector<std::uint32_t> indices;  // triangles
};

// RGBA8, sRGB-encoded, rows from v = 0; sampled with repeat and mipmaps.
struct Texture {
  std::string name;
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
};

struct Lighting {
  std::array<float, 3> sun_direction{0.4f, -0.55f, 0.73f};  // towards the sun, unit
  std::array<float, 3> sun_colour{1.0f, 0.96f, 0.88f};      // linear
  std::array<float, 3> sky_colour{0.32f, 0.36f, 0.42f};     // ambient, linear
  std::uint32_t environment_seed = 1;                       // clouds and distant skyline seen in reflections
};

struct SceneModel {
  std::vector<MeshPart> parts;
  std::vector<Texture> textures;
  Lighting lighting;

  std::size_t triangle_count() const;
  // All parts as one mesh (for Scene::mesh) and the material of each face.
  data::TriMesh to_trimesh(std::vector<std::uint8_t>* face_materials = nullptr) const;
};

}  // namespace ibrflow::scene_synthetic
