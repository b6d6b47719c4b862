// The CAD model database of the object chain (thesis §4.3): each model
// normalised, rendered from fixed viewpoints (108 by default: azimuth 0-350
// deg in 10 deg steps, elevation 0/10/20 deg), with a descriptor per render
// for retrieval.
//
// Model frame: metres, Z up, the model's length along X, origin at the
// centre of its ground contact (bounding-box centre in x, y; lowest z).
// A viewpoint's camera looks at (0, 0, height / 2) from azimuth a (from +X
// towards +Y) and elevation e, `distance` metres away, with a focal length
// that fits the model's bounding sphere in the image.
//
// Artifact (DataType::ModelDatabase):
//   database.json {"ibrflow_cad_database": 1, "size", "distance", "descriptor": {...},
//                  "viewpoints": [{"index", "azimuth_deg", "elevation_deg"}],
//                  "models": [{"index", "name", "file", "dimensions": [l, w, h],
//                              "file_to_model": 16 numbers row-major, "triangles",
//                              "textured", "boundary_edges", "non_manifold_edges",
//                              "warnings": [...], "focal"}],
//                  "skipped": [{"file", "reason"}]}
//   MMM/VVV.png (colour, BGR), MMM/VVV.mask.png (0/255), MMM/VVV.depth.npy (float32)
//   descriptors.npy float32 [models * viewpoints, D]: row m * V + v
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow::cad_database {

struct Viewpoint {
  int index = 0;
  double azimuth_deg = 0, elevation_deg = 0;
};

struct ViewGrid {
  double azimuth_step_deg = 10;
  std::vector<double> elevations_deg{0, 10, 20};
};
// Elevation-major: index = e * azimuths + a.
std::vector<Viewpoint> viewpoints(const ViewGrid& g);

struct CadModel {
  int index = 0;
  std::string name, file;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();  // length (x), width (y), height (z), metres
  Eigen::Matrix4d file_to_model = Eigen::Matrix4d::Identity();
  int triangles = 0;
  bool textured = false;
  long boundary_edges = 0, non_manifold_edges = 0;
  std::vector<std::string> warnings;
  double focal = 0;  // px, of every render of this model
};

// The camera of viewpoint `v` for a model of these dimensions: square
// images of `size` px, `distance` metres away; focal fits the bounding sphere.
data::Camera render_camera(const Eigen::Vector3d& dimensions, const Viewpoint& v, int size, double distance);

// The files of model `model`, as listed in the artifact: "MMM/mesh.ply"
// and the render stem "MMM/VVV".
std::string mesh_file(int model);
std::string render_stem(int model, int view);

// The retrieval descriptor of an object in `bgr` inside `box` (pixels): the
// box made square around its centre (so the aspect shows), resized to
// kDescriptorPx, HOG (kDescriptorCell px cells), L2-normalised. Pixels outside `mask`
// (renders) or, without one, outside the box (photos) are mid-grey, so only
// the object counts.
inline constexpr int kDescriptorPx = 64, kDescriptorCell = 4;
std::vector<float> shape_descriptor(const cv::Mat& bgr, const cv::Rect2d& box, const cv::Mat& mask = {});
int descriptor_dims();

struct Database {
  Artifact artifact;
  int size = 0;
  double distance = 0;
  std::vector<Viewpoint> views;
  std::vector<CadModel> models;
  cv::Mat descriptors;  // CV_32F [models * views, D]

  std::string stem(int model, int view) const { return render_stem(model, view); }
  cv::Mat colour(int model, int view) const;
  cv::Mat mask(int model, int view) const;
  cv::Mat depth(int model, int view) const;
  data::Camera camera(int model, int view) const;
  // The bounds of the mask's pixels (empty when the render shows nothing).
  cv::Rect mask_box(int model, int view) const;
};

// Throws DataError naming the artifact and field on bad data. Without
// `descriptors` the (large) descriptor matrix stays unread.
Database read_database(const Artifact& a, bool descriptors = true);

// A database's meshes (model frame), each read when first asked for;
// nullptr for a model without a mesh file. Reader errors propagate.
class MeshCache {
 public:
  explicit MeshCache(const Database& db) : db_(db) {}
  const data::TriMesh* get(int model);

 private:
  const Database& db_;
  std::map<int, std::unique_ptr<data::TriMesh>> meshes_;
};

}  // namespace ibrflow::cad_database
