// What the preview panel shows for an output: RGBA images decoded from the
// artifact's documented on-disk form (no node library involved), plus text.
//   images / renders: the PNGs of images.json (renders: + per-frame timings)
//   scene: its cameras' images, labelled by camera name
//   superpixels: NNNN.boundaries.png when written, else the label map coloured
//   labels: NNNN.png label images
//   depth_maps (and renders' NNNN.depth.npy): camera Z colour-mapped between the
//   2nd and 98th percentile of the valid (> 0) depths, 0 = black
//   anything else: its JSON files as text
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::editor {

struct PreviewImage {
  std::string label;  // view name or file
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4
};

struct PreviewData {
  std::string type;  // the artifact's data type id
  std::vector<PreviewImage> images;
  std::string text;  // JSON summary (meta, small JSON files)
};

// Throws std::runtime_error naming the folder or file that cannot be read.
PreviewData load_preview(const std::filesystem::path& artifact_dir, std::size_t max_images = 64);

// Colour map of one depth map (float camera Z, 0 = none): RGBA.
PreviewImage colour_depth(const float* z, int width, int height, const std::string& label);
// Distinct colours per integer label, for label maps without an image.
PreviewImage colour_labels(const std::int32_t* ids, int width, int height, const std::string& label);

}  // namespace ibrflow::editor
