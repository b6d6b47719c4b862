// libFuzzer target: a COLMAP model (cameras, images, points3D; text or
// binary by FUZZ_COLMAP_BINARY), split on kSeparator, through import_scene
// with images read: ends in a Scene or a data::DataError.
#include "fuzz_files.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/scene_import/import.h"

#ifndef FUZZ_COLMAP_BINARY
#define FUZZ_COLMAP_BINARY 0
#endif

using namespace ibrflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path model = [] {
    const auto m = fuzz::work_dir() / "model";
    fuzz::write_images(m / "images");
    return m;
  }();
  const char* ext = FUZZ_COLMAP_BINARY ? ".bin" : ".txt";
  const auto parts = fuzz::split(data, size, 3);
  fuzz::write(model / (std::string("cameras") + ext), parts[0]);
  fuzz::write(model / (std::string("images") + ext), parts[1]);
  fuzz::write(model / (std::string("points3D") + ext), parts[2]);
  scene_import::ImportOptions o;
  o.format = FUZZ_COLMAP_BINARY ? scene_import::Format::ColmapBinary : scene_import::Format::ColmapText;
  try {
    (void)scene_import::import_scene(model, o);
    fuzz::outcome("imported");
  } catch (const data::DataError& e) {
    fuzz::outcome(e.what());
  }
  return 0;
}
