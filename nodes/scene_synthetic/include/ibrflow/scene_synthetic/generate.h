// The whole ibr.scene.synthetic pipeline as plain functions: build the
// street, render every path view, split training / held-out, simulate MVS on
// the training views, and write the three artifacts.
#pragma once

#include "ibrflow/scene_synthetic/exposure.h"
#include "ibrflow/scene_synthetic/mvs.h"
#include "ibrflow/scene_synthetic/render.h"
#include "ibrflow/scene_synthetic/street.h"

#include <functional>
#include <optional>
#include <string>

namespace ibrflow::scene_synthetic {

struct Generated {
  SceneModel model;
  std::vector<PathView> path;
  std::vector<ViewRender> renders;  // one per path view
  // Cameras in path order. `train` holds the MVS points and, when asked,
  // the ground-truth mesh; `heldout` has cameras and images only.
  data::Scene train, heldout;
  std::vector<int> train_views, heldout_views;  // path indices
  MvsResult mvs;
  std::vector<std::uint8_t> face_materials;  // of train.mesh
  std::string gl_summary;
  // The placed objects of the model (TruthWriter::set_objects), or null.
  json objects;
};

// `progress(fraction, message)` may throw (Cancelled) to stop. Throws
// NodeError for bad params and when no OpenGL context can be made.
Generated generate(const StreetSpec& spec, const MvsParams& mvs, bool with_mesh,
                   const std::function<void(double, const std::string&)>& progress = {});

// The same pipeline for any model and camera path (ibr.scene.assets feeds
// meshes from files): render, split, MVS. `node` prefixes the OpenGL error,
// `source` becomes Scene::source and `info` extra.synthetic.
Generated generate_from_model(SceneModel model, std::vector<PathView> path, const MvsParams& mvs, bool with_mesh,
                              const std::string& node, const std::string& source, const json& info,
                              const std::function<void(double, const std::string&)>& progress = {});

// The street a scene written by ibr.scene.synthetic shows, from its
// extra.synthetic block (seed, views, heldout_every) and its cameras' size,
// so that build_street gives the same model and its truth can be rendered at
// any camera (fly-throughs); nullopt for scenes of any other origin.
std::optional<StreetSpec> street_spec_of(const data::Scene& scene);

// Exposure that differs between the photos (exposure.h).
void jitter_exposure(Generated& g, const ExposureJitter& j);

// scene:   Scene folder form + mvs_points.npy (int32 [N, 3]: material, outlier
//          0/1, reference view) + mesh_materials.npy (uint8 [F]) with the mesh
// heldout: Scene folder form, no points
// truth:   see truth.h
void write_generated(const Generated& g, ArtifactWriter& scene, ArtifactWriter& heldout, ArtifactWriter& truth);

}  // namespace ibrflow::scene_synthetic
