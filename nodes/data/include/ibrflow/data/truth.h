// The ground truth of a synthetic scene (DataType::DepthMaps), for every view
// of the path (training and held-out), named by the path index NNNN:
//   NNNN.depth.npy      float32 [H, W]     camera-space Z, scene units; 0 = no surface
//   NNNN.normal.npy     float32 [H, W, 3]  world-space unit normal (x, y, z) turned
//                                          towards the camera; 0 = no surface
//   NNNN.material.png   8-bit [H, W]       material id (synthetic/model.h, table in depth.json)
//   NNNN.instance.png   16-bit [H, W]      object id, scenes with placed objects only (objects.h)
//   depth.json          {"ibrflow_depth": 1, "count", "width", "height", "units",
//                        "depth", "normal_frame": "world", "materials": [{id, name}],
//                        "views": [{name, split: "train"|"heldout", index (along the
//                        path), split_index (camera index in its scene), files:
//                        {depth, normal, material}, camera: as in scene.json
//                        (camera_to_json, image empty)}]}
// Written by scene_synthetic::TruthWriter (it needs the renderer's types); read here
// so that consumers which must not link the GL renderer (labelling, evaluation)
// share one reader.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <map>
#include <string>
#include <vector>

namespace ibrflow::data {

struct TruthView {
  std::string name, split;  // camera name; "train" or "heldout"
  int index = 0, split_index = 0;
  Camera camera;
  cv::Mat depth, normal, material;  // CV_32F, CV_32FC3, CV_8U; empty when not read
  cv::Mat instance;                 // CV_16U object ids (objects.h); empty when not read or absent
};

// Material id -> name, as depth.json lists it.
using MaterialTable = std::map<int, std::string>;

struct Truth {
  MaterialTable materials;
  std::vector<TruthView> views;  // in depth.json order
};

// Which per-view files read_truth loads; a consumer that needs only the
// material maps (labelling statistics) skips the large float arrays.
struct TruthParts {
  bool depth = true, normal = true, material = true, instance = false;
  static constexpr TruthParts all() { return {}; }
  static constexpr TruthParts materials_only() { return {false, false, true}; }
};

// Reads depth.json and, for each view, the selected files (each checked
// against the view's camera size). Throws DataError naming the artifact, the
// file and the view on bad data.
Truth read_truth(const Artifact& a, TruthParts parts = TruthParts::all());

}  // namespace ibrflow::data
