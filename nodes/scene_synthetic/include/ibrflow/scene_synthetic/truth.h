// Writes the ground truth of a synthetic scene as a DepthMaps artifact: per
// view NNNN.depth.npy, NNNN.normal.npy, NNNN.material.png and one depth.json.
// The format is documented, and read, in ibrflow/data/truth.h, so that
// consumers of the truth need not link this GL-based library.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/scene_synthetic/render.h"
#include "ibrflow/scene_synthetic/street.h"

namespace ibrflow::scene_synthetic {

// [{"id": 0, "name": "none"}, ...] for every material id.
json material_table();

class TruthWriter {
 public:
  explicit TruthWriter(ArtifactWriter& out) : out_(out) {}
  // Scenes with placed objects (MeshPart::instance > 0): each view also gets
  // NNNN.instance.png and its objects' boxes (data/objects.h), and depth.json
  // the `objects` list (id, model, dimensions, model_to_world, scale).
  // `model` must outlive the writer.
  void set_objects(const SceneModel& model, json objects);
  // One view; `split_index` is its camera index in the training or held-out scene.
  void add(const PathView& view, int split_index, const ViewRender& r);
  // A view another writer wrote, as its depth.json lists it, with its files
  // already copied here: how the chunks of a node join their truth.
  void add_written(json view, int width, int height);
  // Writes depth.json; call once after the last add().
  void finish(const std::string& units);

 private:
  ArtifactWriter& out_;
  json views_ = json::array();
  const SceneModel* model_ = nullptr;
  json objects_;
  int width_ = 0, height_ = 0;
};

}  // namespace ibrflow::scene_synthetic
