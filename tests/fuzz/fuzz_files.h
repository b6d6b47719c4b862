// Shared by the reader fuzz targets: the readers read files, so each input
// is split into the files of one scene and written to a per-process temp
// folder; the target then calls the real reader on it. Only data::DataError
// (the documented error of every reader) is an expected outcome; anything
// else escapes to libFuzzer as a finding.
#pragma once

#include "ibrflow/fsutil.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace ibrflow::fuzz {

namespace fs = std::filesystem;

// Between the files of one input, in seeds and in the dictionaries.
inline constexpr std::string_view kSeparator = "\n=====\n";

// The input's parts: exactly `n`, the last taking the rest (missing ones empty).
inline std::vector<std::string> split(const std::uint8_t* data, std::size_t size, std::size_t n) {
  std::string_view in(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts;
  while (parts.size() + 1 < n) {
    const auto k = in.find(kSeparator);
    if (k == std::string_view::npos) break;
    parts.emplace_back(in.substr(0, k));
    in.remove_prefix(k + kSeparator.size());
  }
  parts.emplace_back(in);
  parts.resize(n);
  return parts;
}

inline void write(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(s.data(), static_cast<std::streamsize>(s.size()));
}

// $TMPDIR/ibrflow-fuzz-<pid>-...: removed at exit (parallel jobs each get
// their own). Never destroyed: the exit handler runs after the destructors
// of statics constructed before it was registered.
inline const fs::path& work_dir() {
  static const fs::path* dir = [] {
    const auto* d = new fs::path(fs::temp_directory_path() / unique_name("ibrflow-fuzz"));
    fs::create_directories(*d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(work_dir(), ec);
    });
    return d;
  }();
  return *dir;
}

// Images the seeds name, 4x3: a.png, b.jpg, whole; c.jpg cut in its data;
// d.png cut before IEND. Written once per process into `dir`.
inline void write_images(const fs::path& dir) {
  fs::create_directories(dir);
  cv::Mat img(3, 4, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::imwrite((dir / "a.png").string(), img);
  cv::imwrite((dir / "b.jpg").string(), img);
  std::vector<std::uint8_t> jpg, png;
  cv::imencode(".jpg", img, jpg);
  cv::imencode(".png", img, png);
  write(dir / "c.jpg", std::string(jpg.begin(), jpg.begin() + static_cast<long>(jpg.size() * 3 / 4)));
  write(dir / "d.png", std::string(png.begin(), png.end() - 12));
}

// IBRFLOW_FUZZ_VERBOSE=1: says how each input ended, to check that seeds
// reach the end of the import rather than its first check.
inline void outcome(const char* what) {
  static const bool verbose = std::getenv("IBRFLOW_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%s\n", what);
}

}  // namespace ibrflow::fuzz
