// Building the database from mesh files: find the models of a folder,
// normalise each into the model frame (database.h), check its topology,
// render its viewpoints and describe each render.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/cad_database/database.h"
#include "ibrflow/scene_synthetic/model.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace ibrflow::cad_database {

struct BuildOptions {
  std::string models;   // a folder (one model per subfolder, or mesh files) or one mesh file
  std::string exclude;  // ';'-separated model names left out
  bool y_up = true;     // the files' up axis is y (TORCS/OBJ exports), else z
  // Which horizontal file axis is the model's length: "auto" takes the longer.
  std::string length_axis = "auto";
  double scale = 1.0;  // file units -> metres
  int size = 128;      // render size, px
  double distance = 8.0;
  double azimuth_step_deg = 10;
  double elevation_min_deg = 0, elevation_max_deg = 20, elevation_step_deg = 10;
  bool strict = false;  // a model that cannot be used fails the node instead of being skipped
};

ViewGrid view_grid(const BuildOptions& o);

// The mesh files of `path`: the file itself, or in a folder every mesh file
// (.obj .ply .gltf .glb .off .stl .dae .3ds .fbx) at its top level and, per
// subfolder, its model.* (else its first mesh file by name), sorted by path.
std::vector<std::filesystem::path> model_files(const std::filesystem::path& path);

struct NormalisedModel {
  CadModel info;
  scene_synthetic::SceneModel mesh;  // in the model frame
};

// Loads `file` (Assimp, through ibr.scene.assets' loader: car materials
// paint / window), moves it into the model frame and measures it. Throws
// NodeError naming the file when it cannot be read or is degenerate (no
// extent along an axis); records open borders, non-manifold edges and a
// missing texture as warnings.
NormalisedModel normalise_model(const std::filesystem::path& file, const BuildOptions& o);

// Open-border and non-manifold edge counts of a triangle soup, vertices
// welded within `weld` (so per-face vertex copies count as one).
struct EdgeCounts {
  long boundary = 0, non_manifold = 0, edges = 0;
};
EdgeCounts edge_counts(const scene_synthetic::SceneModel& m, double weld = 1e-5);

// Renders model `index` from every viewpoint into `out` (MMM/VVV.png,
// .mask.png, .depth.npy, MMM/mesh.ply) and appends one descriptor per
// viewpoint to `descriptors`. Sets info.focal. `tick` is called per render.
void render_model(NormalisedModel& m, int index, const std::vector<Viewpoint>& views, int size, double distance,
                  ArtifactWriter& out, std::vector<float>& descriptors, const std::function<void()>& tick = {});

json model_to_json(const CadModel& m);

}  // namespace ibrflow::cad_database
