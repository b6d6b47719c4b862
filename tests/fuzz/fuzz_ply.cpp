// libFuzzer target: the scene form's PLY readers (points.ply, mesh.ply):
// any file ends in points / a mesh or a data::DataError.
#include "fuzz_files.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ply.h"                     // nodes/data/src: the scene form's own layout

using namespace ibrflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path file = fuzz::work_dir() / "fuzz.ply";
  fuzz::write(file, std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)data::read_points_ply(file);
    fuzz::outcome("points read");
  } catch (const data::DataError& e) {
    fuzz::outcome(e.what());
  }
  try {
    (void)data::read_mesh_ply(file);
    fuzz::outcome("mesh read");
  } catch (const data::DataError& e) {
    fuzz::outcome(e.what());
  }
  return 0;
}
