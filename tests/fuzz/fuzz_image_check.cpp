// libFuzzer target: the PNG/JPEG completeness check the importers run on
// every image, on bytes in memory (import with decoding) and read at
// offsets from a file (header-only import). Both must agree: a problem found
// in memory must be the one image_size() reports for the same file.
#include "fuzz_files.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "util.h"                    // nodes/scene_import/src

#include <string_view>

using namespace ibrflow;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fuzz::fs::path file = fuzz::work_dir() / "image";
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string problem = scene_import::detail::image_bytes_problem(bytes);
  // Only PNG and JPEG are checked; other bytes would only fuzz OpenCV's decoders.
  const std::string_view head(bytes.data(), std::min<std::size_t>(bytes.size(), 8));
  if (head.rfind("\xFF\xD8", 0) != 0 && head.rfind("\x89PNG\r\n\x1A\n", 0) != 0) return 0;
  fuzz::write(file, bytes);
  std::string error;
  try {
    (void)scene_import::detail::image_size(file, "fuzz");
  } catch (const data::DataError& e) {
    error = e.what();
  }
  fuzz::outcome(error.empty() ? "whole" : error.c_str());
  if (!problem.empty() && error.find(problem) == std::string::npos) __builtin_trap();
  return 0;
}
