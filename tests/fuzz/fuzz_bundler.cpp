// libFuzzer target: bundle.out and list.txt, split on kSeparator, through
// import_scene with images read: ends in a Scene or a data::DataError.
#include "fuzz_files.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/scene_import/import.h"

using namespace ibrflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path dir = [] {
    const auto d = fuzz::work_dir() / "bundler";
    fuzz::write_images(d);
    return d;
  }();
  const auto parts = fuzz::split(data, size, 2);
  fuzz::write(dir / "bundle.out", parts[0]);
  fuzz::write(dir / "list.txt", parts[1]);
  scene_import::ImportOptions o;
  o.format = scene_import::Format::Bundler;
  try {
    (void)scene_import::import_scene(dir / "bundle.out", o);
    fuzz::outcome("imported");
  } catch (const data::DataError& e) {
    fuzz::outcome(e.what());
  }
  return 0;
}
