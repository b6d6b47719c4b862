// The ground truth of a synthetic scene as a DepthMaps artifact, for every
// view of the path (training and held-out), named by the path index NNNN:
//   NNNN.depth.npy      float32 [H, W]     camera-space Z, scene units; 0 = no surface
//   NNNN.normal.npy     float32 [H, W, 3]  world-space unit normal (x, y, z) turned
//                                          towards the camera; 0 = no surface
//   NNNN.material.png   8-bit [H, W]       material id (model.h, table in depth.json)
//   depth.json          {"ibrflow_depth": 1, "count", "width", "height", "units",
//                        "depth", "normal_frame": "world", "materials": [{id, name}],
//                        "views": [{name, split: "train"|"heldout", index (along the
//                        path), split_index (camera index in its scene), files:
//                        {depth, normal, material}, camera: as in scene.json
//                        (data::camera_to_json, image empty)}]}
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/synthetic/render.h"
#include "ibrflow/synthetic/street.h"

namespace ibrflow::synthetic {

// [{"id": 0, "name": "none"}, ...] for every material id.
json material_table();

class TruthWriter {
 public:
  explicit TruthWriter(ArtifactWriter& out) : out_(out) {}
  // One view; `split_index` is its camera index in the training or held-out scene.
  void add(const PathView& view, int split_index, const ViewRender& r);
  // Writes depth.json; call once after the last add().
  void finish(const std::string& units);

 private:
  ArtifactWriter& out_;
  json views_ = json::array();
  int width_ = 0, height_ = 0;
};

struct TruthView {
  std::string name, split;
  int index = 0, split_index = 0;
  data::Camera camera;
  cv::Mat depth, normal, material;  // CV_32F, CV_32FC3, CV_8U
};

// Reads depth.json and, for each view, its three files; throws
// data::DataError naming the file on bad data.
std::vector<TruthView> read_truth(const Artifact& a);

}  // namespace ibrflow::synthetic
