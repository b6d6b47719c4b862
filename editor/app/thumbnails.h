// Node thumbnails: the first image of an output, decoded and shrunk on a
// worker thread (a superpixel map or a dozen PNGs take longer than a frame),
// uploaded as a small GL texture and kept by artifact folder, so a node that
// was run again (a new folder) gets a new thumbnail and an unchanged one none.
#pragma once

#include "ibrflow/data_types.h"

#include <cstdint>
#include <filesystem>
#include <future>
#include <map>
#include <string>

namespace ibrflow::editor {

// Outputs whose first image the preview decoder can show.
bool thumbnail_type(DataType t);

class Thumbnails {
 public:
  struct Texture {
    unsigned id = 0;  // 0: none (decoding failed or the output has no image)
    int width = 0, height = 0;
  };

  Thumbnails() = default;
  ~Thumbnails();  // frees the textures: the GL context must still be current
  Thumbnails(const Thumbnails&) = delete;
  Thumbnails& operator=(const Thumbnails&) = delete;

  // The folder's thumbnail once decoded; starts decoding on first request.
  const Texture* get(const std::filesystem::path& artifact_dir);
  // Uploads what the workers finished; call once per frame on the GL thread.
  void poll();
  bool pending() const { return !loading_.empty(); }
  // Changes whenever a thumbnail becomes available (for the canvas cache key).
  std::uint64_t generation() const { return generation_; }

 private:
  struct Pixels {
    int width = 0, height = 0;
    std::string rgba;
  };
  std::map<std::filesystem::path, std::future<Pixels>> loading_;
  std::map<std::filesystem::path, Texture> ready_;
  std::uint64_t generation_ = 0;
};

}  // namespace ibrflow::editor
