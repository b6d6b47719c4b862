// Reading calibrated scenes from other tools into ibrflow's Scene
// (nodes/data/include/ibrflow/data/scene.h): COLMAP sparse (text, binary)
// with optional dense outputs, Bundler v0.3, NeRF/Instant-NGP transforms.json.
//
// Where things are looked for (`path` is a folder or one of the files):
//   COLMAP   cameras/images/points3D .bin or .txt in path, path/sparse/0 or
//            path/sparse; images in <model>/images, <model>/../images or
//            <model>/../../images; dense outputs (fused.ply,
//            meshed-poisson.ply, meshed-delaunay.ply) in the project folder,
//            its dense/ or dense/0/.
//   Bundler  bundle.out in path or path/bundle; list.txt beside bundle.out or
//            one folder up; image paths relative to list.txt's folder.
//   NeRF     transforms.json (else transforms_train.json); file_path relative
//            to the json's folder, with .png/.jpg appended when it has none.
// Point a node at the project folder rather than the model folder: the
// folder's content is the node's cache key, so images then count too.
//
// Bad input is refused, naming the file, line/record and field: every file
// read must be a regular file (a FIFO or device is never opened to block or
// stream); ids and indices must be in 0..2^31-1 (point ids 0..2^63-1),
// image sides in 1..2^20, every other number finite with |v| <= 1e12; PNG
// and JPEG images must be whole (IEND / EOI present), checked also when
// only their headers are read.
#pragma once

#include "ibrflow/data/scene.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ibrflow::scene_import {

enum class Format { Auto, ColmapText, ColmapBinary, Bundler, Nerf };
// "auto", "colmap-text", "colmap-bin", "bundler", "nerf"
std::string_view to_string(Format f);
std::optional<Format> format_from_string(std::string_view s);
// Every format with its name, in the order above (the node's choices).
std::vector<std::pair<std::string, Format>> format_names();

struct ImportOptions {
  Format format = Format::Auto;
  bool normalise = true;             // recentre/rescale (data::normalise_scene)
  bool load_images = true;           // read (and undistort) the images; their files are checked either way
  std::filesystem::path images_dir;  // empty: the format's usual place
  // Called per image with the fraction done; may be empty.
  std::function<void(double fraction, const std::string& message)> progress;
  // Called per image; throws to stop (the node passes NodeContext::check_cancel).
  std::function<void()> check_cancel;
};

struct Imported {
  data::Scene scene;             // pinhole, undistorted, normalised if asked
  std::vector<cv::Mat> images;   // camera order, BGR 8-bit (empty if !load_images)
  Format format = Format::Auto;  // what was read
  std::string detected_from;     // which file decided the format, relative to the path given
  std::vector<std::string> warnings;
};

// Which format `path` holds; `decided_by` gets the deciding file relative to
// `path`. Throws data::DataError when nothing supported is there.
Format detect_format(const std::filesystem::path& path, std::string* decided_by = nullptr);
// Throws data::DataError naming the file and line or record on bad input.
// scene.extra gets "format", "detected_from", "warnings", "camera_models"
// and, when dense outputs were read, "dense".
Imported import_scene(const std::filesystem::path& path, const ImportOptions& opt = {});

}  // namespace ibrflow::scene_import
