// What every format reader produces before the common finishing step: views
// with their (possibly distorted) lens, points with observations still in
// the distorted image, image files located but not yet read.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow/scene_import/lens.h"

#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::scene_import::detail {

namespace fs = std::filesystem;

struct RawView {
  std::string name;   // the user's image name
  fs::path image;     // located file (finish() reports it when missing)
  std::string where;  // the record that named the image, for messages
  std::size_t lens = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

struct RawScene {
  Format format = Format::Auto;
  std::string detected_from;
  std::string source;
  std::vector<Lens> lenses;
  std::vector<RawView> views;
  std::vector<data::ScenePoint> points;  // observation pixels in the distorted images
  std::optional<data::TriMesh> mesh;
  std::vector<std::string> warnings;
  json extra = json::object();
};

// Per-format readers; `opt.images_dir` overrides where images are looked for.
RawScene read_colmap(const fs::path& model_dir, bool binary, const ImportOptions& opt);
RawScene read_bundler_scene(const fs::path& bundle_out, const ImportOptions& opt);
RawScene read_nerf(const fs::path& transforms_json, const ImportOptions& opt);

// Undistorts observations and images, checks every image (exists, size
// matches its lens), warns about points behind their cameras, normalises.
Imported finish(RawScene raw, const ImportOptions& opt);

// A rotation from a matrix that should be one; DataError "<where>: ..." when
// it is far from orthonormal, else the nearest rotation (SVD).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m, const std::string& where);

}  // namespace ibrflow::scene_import::detail
