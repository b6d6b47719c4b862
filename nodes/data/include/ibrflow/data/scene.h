// The calibrated scene every IBR node consumes, and its on-disk form.
//
// Conventions (decided once, see docs/ARCHITECTURE.md): pinhole K in pixels
// with pixel centres at integer + 0.5 (COLMAP); world->camera x_c = R x_w + t;
// the camera looks down +Z with +Y down in the image. Scenes are normalised
// on import (median camera centre at the origin, unit median camera-to-point
// distance) for precision; `to_internal` maps the user's frame to ours.
//
// Folder form:
//   scene.json   {"ibrflow_scene": 1, "format", "source", "to_internal": {scale, R, t},
//                 "cameras": [{name, image, width, height, fx, fy, cx, cy, R[9], t[3]}],
//                 "points": N, "observations": M, "mesh": bool, "extra": {...}}
//   images/NNNN.png   one per camera, undistorted, 8-bit sRGB
//   points.ply        binary PLY: double x y z, uchar red green blue, float error
//   tracks.npy        float64 [M, 4]: point index, view index, x px, y px
//   mesh.ply          optional binary PLY: double vertices, int triangles
#pragma once

#include "ibrflow/artifact.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::data {

struct Camera {
  std::string name;   // the user's image name
  std::string image;  // file in the scene folder
  int width = 0, height = 0;
  double fx = 1, fy = 1, cx = 0, cy = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d centre() const { return -R.transpose() * t; }
  Eigen::Vector3d to_camera(const Eigen::Vector3d& X) const { return R * X + t; }
  // Pixel position of a camera-space point (z must be > 0).
  Eigen::Vector2d project_camera(const Eigen::Vector3d& xc) const {
    return {fx * xc.x() / xc.z() + cx, fy * xc.y() / xc.z() + cy};
  }
  // False when X is behind the camera (or on its plane).
  bool project(const Eigen::Vector3d& X, Eigen::Vector2d& px, double* depth = nullptr) const;
  Eigen::Matrix3d K() const;
  // Unit ray direction in world space through pixel (x, y).
  Eigen::Vector3d ray(double x, double y) const;
};

struct Observation {
  int view = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
};

struct ScenePoint {
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
  std::array<std::uint8_t, 3> rgb{128, 128, 128};
  double error = 0;  // reprojection error from the source, px
  std::vector<Observation> track;
};

struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
};

// x_internal = scale * R * x_user + t
struct Similarity {
  double scale = 1;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (R * x) + t; }
  Eigen::Vector3d invert(const Eigen::Vector3d& y) const { return R.transpose() * (y - t) / scale; }
  Similarity then(const Similarity& next) const;  // next ∘ this
};

struct Scene {
  std::string format;  // "colmap-text", "colmap-bin", "bundler", "nerf", "synthetic", ...
  std::string source;  // where it came from, for reports (no absolute paths)
  std::vector<Camera> cameras;
  std::vector<ScenePoint> points;
  std::optional<TriMesh> mesh;
  Similarity to_internal;
  json extra = json::object();
};

// Applies `s` to cameras, points and mesh and composes it into to_internal.
void transform_scene(Scene& scene, const Similarity& s);
// Median camera centre to the origin, unit median camera-to-point distance
// (camera-to-camera when there are no points). Returns the applied transform.
// Throws DataError for a scene without cameras or whose extent is degenerate.
Similarity normalise_scene(Scene& scene);

// Throws DataError naming the first non-finite value or bad camera.
void check_scene(const Scene& scene, const std::string& where);

struct SceneSummary {
  int views = 0;
  std::size_t points = 0;
  std::size_t observations = 0;
  int width = 0, height = 0;  // of the first view
  double mean_track_length = 0;
  double mean_reprojection_error_px = 0;  // recomputed from the cameras, not the stored error
  std::vector<std::size_t> points_per_view;
  json to_json() const;
};
SceneSummary summarize(const Scene& scene);

// One camera as scene.json holds it: {name, image, width, height, fx, fy,
// cx, cy, R[9] row-major, t[3]}; for other artifacts that list cameras.
json camera_to_json(const Camera& c);
// Throws json::exception for a missing field, DataError naming `where` for
// a malformed R or t.
Camera camera_from_json(const json& j, const std::string& where);

// Writes the folder form; `images` are in camera order (BGR, 8-bit) and
// each camera's `image` field is set to its file.
void write_scene(ArtifactWriter& out, Scene scene, const std::vector<cv::Mat>& images);
// For scenes too large to hold every image: write_scene_image puts camera
// i's image where write_scene would, as each is made, and write_scene_files
// writes the rest once every camera's image is there.
void write_scene_image(ArtifactWriter& out, std::size_t i, const Camera& camera, const cv::Mat& image);
void write_scene_files(ArtifactWriter& out, Scene scene);
// What of a scene a reader needs. A chunk over views needs the cameras, and
// at most its own views' observations: reading every point and track in
// every chunk made a chunked run O(views^2) (1.9 M points, 12.5 M
// observations, 0.7 s per read at 1,000 views).
struct SceneParts {
  bool points = true;  // false: cameras only (no points, tracks or mesh)
  bool mesh = true;
  // Observations of views outside [first_view, end_view) are checked and
  // dropped; every point is kept, so point indices are the scene's.
  int first_view = 0;
  int end_view = std::numeric_limits<int>::max();
};
// Everything but the images; throws DataError naming the file on bad data.
Scene read_scene(const Artifact& a, const SceneParts& parts = {});
cv::Mat read_scene_image(const Artifact& a, const Camera& cam);

void write_mesh_ply(const std::filesystem::path& file, const TriMesh& m);
TriMesh read_mesh_ply(const std::filesystem::path& file);

}  // namespace ibrflow::data
