// A temp folder per test, removed afterwards, for tests that touch disk.
#pragma once

#include "ibrflow/fsutil.h"

#include <filesystem>
#include <string>
#include <system_error>

namespace ibrflow::test {

class TempDir {
 public:
  TempDir() : path_(std::filesystem::temp_directory_path() / ibrflow::unique_name("ibrflow-test")) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;  // a test that failed half-way must not also throw here
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& rel) const { return path_ / rel; }

 private:
  std::filesystem::path path_;
};

}  // namespace ibrflow::test
