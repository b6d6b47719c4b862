// libFuzzer target: a transforms.json through import_scene with images
// read: ends in a Scene or a data::DataError.
#include "fuzz_files.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/scene_import/import.h"

using namespace ibrflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path dir = [] {
    const auto d = fuzz::work_dir() / "nerf";
    fuzz::write_images(d);
    return d;
  }();
  fuzz::write(dir / "transforms.json", std::string(reinterpret_cast<const char*>(data), size));
  scene_import::ImportOptions o;
  o.format = scene_import::Format::Nerf;
  try {
    (void)scene_import::import_scene(dir / "transforms.json", o);
    fuzz::outcome("imported");
  } catch (const data::DataError& e) {
    fuzz::outcome(e.what());
  }
  return 0;
}
