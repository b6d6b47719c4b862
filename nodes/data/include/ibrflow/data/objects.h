// The on-disk forms of the object chain (thesis ch. 4): detections, the
// objects they group into, placed models, and the objects of a synthetic
// scene's ground truth.
//
// Boxes are in continuous pixel coordinates: pixel (i, j) covers
// [i, i + 1) x [j, j + 1), so a box of the pixels 0..9 is [0, 10).
//
// detections (DataType::Detections), detections.json:
//   {"ibrflow_detections": 1, "detector": "...", "info": {...},
//    "views": [{"view": name, "width", "height",
//               "boxes": [{"box": [x0, y0, x1, y1], "score", "class",
//                          "truncated", "component", "object", "inferred"}]}],
//    "objects": [{"id", "centre": [x, y, z], "radius", "views": [indices],
//                 "detected_in": n}]}          (multi-view grouping; may be empty)
//
// object_poses (DataType::ObjectPoses), poses.json:
//   {"ibrflow_poses": 1, "info": {...},
//    "objects": [{"object", "ranked": [{"model", "name", "score"}],
//                 "views": [{"view", "viewpoint", "azimuth_deg", "elevation_deg", "score"}],
//                 "posed", "model", "name", "model_to_world": 16 numbers row-major, "scale",
//                 "residual", "extra": {...}}]}
//   model_to_world maps the database's normalised model frame (metres, Z up,
//   length along +X, origin at the centre of the ground contact) to the
//   scene; it includes the scale.
//
// ground truth (DataType::DepthMaps, truth.h) of scenes with placed objects:
//   NNNN.instance.png (16-bit, object id per pixel, 0 = none) listed as
//   files.instance of each view; depth.json "objects": [{"id", "model" (file),
//   "name", "dimensions": [length, width, height] m, "model_to_world",
//   "scale"}] and per view "objects": [{"id", "box", "amodal_box", "pixels",
//   "truncated"}] (box: the visible pixels; amodal_box: the whole projected
//   model clipped to the image; truncated: the projection leaves the image).
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

namespace ibrflow::data {

struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 > x0 ? x1 - x0 : 0.0; }
  double height() const { return y1 > y0 ? y1 - y0 : 0.0; }
  double area() const { return width() * height(); }
  Eigen::Vector2d centre() const { return {0.5 * (x0 + x1), 0.5 * (y0 + y1)}; }
  bool empty() const { return !(x1 > x0 && y1 > y0); }
};
// Intersection over union; 0 when either box is empty.
double iou(const Box& a, const Box& b);
// The box clipped to [0, w) x [0, h).
Box clip(const Box& b, int w, int h);
// Touches the image border (within `margin` px): the object may go on beyond it.
bool touches_border(const Box& b, int w, int h, double margin = 1.0);

struct Detection {
  Box box;
  double score = 0;
  std::string cls = "car";
  bool truncated = false;
  int component = -1;     // detector component (a viewpoint cluster); -1: none
  int object = -1;        // multi-view object it belongs to; -1: ungrouped
  bool inferred = false;  // added where the object projects but the detector missed it
};

struct ViewDetections {
  std::string view;
  int width = 0, height = 0;
  std::vector<Detection> boxes;
};

struct DetectedObject {
  int id = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
  std::vector<int> views;  // indices into Detections::views where it projects
  int detected_in = 0;     // views where the detector found it
};

struct Detections {
  std::string detector;
  json info = json::object();
  std::vector<ViewDetections> views;
  std::vector<DetectedObject> objects;
};

void write_detections(ArtifactWriter& out, const Detections& d);
// Throws DataError naming the artifact, view and field.
Detections read_detections(const Artifact& a);

// The object nodes that made a result, for the cost of the whole branch:
// `info["chain"]` of detections and poses lists {"node", "type", "seconds"}
// (wall time), each node appending itself to its input's list.
json chain_with(const json& upstream_info, const std::string& node, const std::string& type, double seconds);

// Greedy non-maximum suppression: indices of the kept boxes, best first; a
// box is dropped when its IoU with a kept one exceeds `threshold`.
std::vector<int> non_maximum_suppression(const std::vector<Detection>& boxes, double threshold);

struct RankedModel {
  int model = -1;  // index in the database
  std::string name;
  double score = 0;
};

struct ObjectViewMatch {
  std::string view;
  int viewpoint = -1;  // index of the database's viewpoint
  double azimuth_deg = 0, elevation_deg = 0, score = 0;
};

struct ObjectPose {
  int object = 0;
  std::vector<RankedModel> ranked;  // best first
  std::vector<ObjectViewMatch> views;
  bool posed = false;
  int model = -1;
  std::string name;
  Eigen::Matrix4d model_to_world = Eigen::Matrix4d::Identity();
  double scale = 1, residual = 0;
  json extra = json::object();
};

struct ObjectPoses {
  json info = json::object();
  std::vector<ObjectPose> objects;
};

void write_object_poses(ArtifactWriter& out, const ObjectPoses& p);
ObjectPoses read_object_poses(const Artifact& a);

struct TruthObject {
  int id = 0;
  std::string model, name;                               // mesh file and its folder's or file's name
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();  // length, width, height in metres
  Eigen::Matrix4d model_to_world = Eigen::Matrix4d::Identity();
  double scale = 1;
};

struct TruthObjectView {
  int id = 0;
  Box box, amodal;
  long pixels = 0;
  bool truncated = false;
};

struct TruthObjects {
  std::vector<TruthObject> objects;
  std::map<std::string, std::vector<TruthObjectView>> views;  // by camera name
};

json matrix_to_json(const Eigen::Matrix4d& m);
Eigen::Matrix4d matrix_from_json(const json& j, const std::string& where);
json box_to_json(const Box& b);
Box box_from_json(const json& j, const std::string& where);

// The objects of a ground-truth artifact; empty when it lists none.
TruthObjects read_truth_objects(const Artifact& truth);

}  // namespace ibrflow::data
