// Dense per-pixel feature maps per view (DataType::Features):
//   features.json   {"ibrflow_features": 1, "kind": "daisy", "channels": C,
//                    "options": {...the producer's, as it reads them back},
//                    "views": [{name, camera: camera_to_json at the maps' size,
//                               file: "NNNN.<kind>.npy"}]}
//   NNNN.<kind>.npy float32 [H, W, C], H and W the view camera's size
// The maps may be smaller than the scene's images: each view's camera is
// the scene's, scaled to the maps.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ibrflow::data {

struct FeatureView {
  std::string name;
  Camera camera;  // of the map's size
  cv::Mat map;    // CV_32FC(channels)
};

struct FeatureSet {
  std::string kind;  // "daisy", ...: names the files and tells readers what the channels mean
  json options = json::object();
  int channels = 0;
  std::vector<FeatureView> views;
};

// The camera of a map of width x height made from camera c's image: scaled
// per axis by the size reached, since pixel edges at integers scale with
// the image.
Camera camera_at_size(const Camera& c, int width, int height);

// Throws DataError for a map that is not CV_32F with `channels` channels or
// not its camera's size, or a kind that is not a plain file-name word.
void write_features(ArtifactWriter& out, const FeatureSet& f);
// Throws DataError naming the artifact, file and field on anything malformed.
FeatureSet read_features(const Artifact& a);

}  // namespace ibrflow::data
