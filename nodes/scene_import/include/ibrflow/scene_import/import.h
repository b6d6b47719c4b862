// Reading calibrated scenes from other tools into ibrflow's Scene
// (nodes/common/include/ibrflow/data/scene.h): COLMAP sparse (text, binary)
// with optional dense outputs, Bundler v0.3, NeRF/Instant-NGP transforms.json.
#pragma once

#include "ibrflow/data/scene.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::scene_import {

enum class Format { Auto, ColmapText, ColmapBinary, Bundler, Nerf };
std::string_view to_string(Format f);
std::optional<Format> format_from_string(std::string_view s);

struct ImportOptions {
  Format format = Format::Auto;
  bool normalise = true;       // recentre/rescale (data::normalise_scene)
  bool load_images = true;     // read (and undistort) the images
  std::filesystem::path images_dir;  // empty: the format's usual place
};

struct Imported {
  data::Scene scene;             // pinhole, undistorted, normalised if asked
  std::vector<cv::Mat> images;   // camera order, BGR 8-bit (empty if !load_images)
  Format format = Format::Auto;  // what was read
  std::string detected_from;     // which file decided the format, for reports
  std::vector<std::string> warnings;
};

// Throws data::DataError naming the file and line or record on bad input.
Format detect_format(const std::filesystem::path& path, std::string* decided_by = nullptr);
Imported import_scene(const std::filesystem::path& path, const ImportOptions& opt = {});

}  // namespace ibrflow::scene_import
