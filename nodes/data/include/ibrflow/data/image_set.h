// The on-disk form of an ImageSet artifact, shared by every node that reads
// or writes images.
//
// images.json:
//   {"count": N, "width": W, "height": H, "channels": 1|3|4,
//    "encoding": "srgb8" | "linear16",
//    "names": ["view0", ...], "files": ["0000.png", ...]}
// plus one PNG per image: 8-bit for srgb8, 16-bit for linear16. In memory the
// images are cv::Mat in OpenCV's channel order (BGR / BGRA), CV_8U or CV_16U,
// so what imread gives back is what was written.
#pragma once

#include "ibrflow/artifact.h"

#include <opencv2/core.hpp>

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ibrflow::data {

// A malformed artifact or an image that does not fit its set; the message
// names the artifact folder and, where one is involved, the file.
struct DataError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class Encoding { Srgb8, Linear16 };
std::string_view to_string(Encoding e);
std::optional<Encoding> encoding_from_string(std::string_view s);

struct ImageSetInfo {
  int count = 0;
  int width = 0;
  int height = 0;
  int channels = 0;
  Encoding encoding = Encoding::Srgb8;
  std::vector<std::string> names;
  std::vector<std::string> files;  // relative to the artifact folder

  int cv_type() const;  // CV_8UC3 etc.
  std::size_t pixels_per_image() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

struct ImageSet {
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
};

// Writes images one at a time, so a node never has to hold a whole set.
// The first image fixes size, channels and depth; later ones must match.
class ImageSetWriter {
 public:
  explicit ImageSetWriter(ArtifactWriter& out);
  // An empty name becomes the index ("0003"); names must be unique.
  void add(const cv::Mat& image, std::string name = {});
  // Writes images.json; call once, after the last add().
  const ImageSetInfo& finish();
  int count() const { return info_.count; }

 private:
  std::string where() const;
  ArtifactWriter& out_;
  ImageSetInfo info_;
  bool finished_ = false;
};

void write_image_set(ArtifactWriter& out, const std::vector<cv::Mat>& images,
                     const std::vector<std::string>& names = {});

// Reads images.json on construction (throws DataError), images on demand.
class ImageSetReader {
 public:
  explicit ImageSetReader(const Artifact& a);
  const ImageSetInfo& info() const { return info_; }
  std::size_t size() const { return info_.files.size(); }
  const std::string& name(std::size_t i) const { return info_.names.at(i); }
  // Loads image i and checks it against images.json.
  cv::Mat load(std::size_t i) const;

 private:
  Artifact a_;
  ImageSetInfo info_;
};

ImageSet read_image_set(const Artifact& a);
ImageSetInfo read_image_set_info(const Artifact& a);

}  // namespace ibrflow::data
