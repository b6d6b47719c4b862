// A COLMAP sparse model as the files hold it (before undistortion or any
// change of convention), with readers and writers of both its forms: text
// (cameras.txt, images.txt, points3D.txt) and little-endian binary
// (cameras.bin, images.bin, points3D.bin) as COLMAP's read_write_model.py.
// Readers check syntax and values per line/record; cross-references (camera
// ids, track entries) are checked when the model becomes a Scene.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace ibrflow::scene_import {

struct CameraModelInfo {
  int id;                 // COLMAP's model id, as stored in cameras.bin
  std::string_view name;  // as in cameras.txt
  int num_params;
};
// nullptr when COLMAP has no such model.
const CameraModelInfo* colmap_camera_model(std::string_view name);
const CameraModelInfo* colmap_camera_model(int id);

struct ColmapCamera {
  int id = 0;
  std::string model;  // "SIMPLE_RADIAL", ...
  std::uint64_t width = 0, height = 0;
  std::vector<double> params;
  std::size_t line = 0;  // text: line number; binary: record number (both from 1)
};

struct ColmapPoint2D {
  double x = 0, y = 0;           // pixels, centres at integer + 0.5
  std::int64_t point3d_id = -1;  // -1: not triangulated
};

struct ColmapImage {
  int id = 0;
  std::array<double, 4> q{1, 0, 0, 0};  // world->camera rotation, qw qx qy qz
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int camera_id = 0;
  std::string name;
  std::vector<ColmapPoint2D> points2d;
  std::size_t line = 0;
};

struct ColmapTrackElement {
  int image_id = 0;
  int point2d_idx = 0;
};

struct ColmapPoint3D {
  std::uint64_t id = 0;
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  double error = 0;
  std::vector<ColmapTrackElement> track;
  std::size_t line = 0;
};

struct ColmapModel {
  std::vector<ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint3D> points;
  bool binary = false;
  // The files read, for messages; set by the readers.
  std::filesystem::path cameras_file, images_file, points_file;

  // "images.txt line 7" / "images.bin record 3"
  std::string where(const std::filesystem::path& file, std::size_t line) const;
  // Sets `binary` and the three file names of the form in `dir`.
  void set_files(const std::filesystem::path& dir, bool binary_form);
};

// Throw data::DataError naming the file and line/record.
ColmapModel read_colmap_text(const std::filesystem::path& dir);
ColmapModel read_colmap_binary(const std::filesystem::path& dir);
// Write the three files into `dir` (created), each atomically; doubles
// round-trip exactly in both forms.
void write_colmap_text(const ColmapModel& m, const std::filesystem::path& dir);
void write_colmap_binary(const ColmapModel& m, const std::filesystem::path& dir);

}  // namespace ibrflow::scene_import
