// SHA-256 (FIPS 180-4), for cache keys and artifact checksums.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace ibrflow {

class Sha256 {
 public:
  Sha256();
  Sha256& update(const void* data, std::size_t n);
  Sha256& update(std::string_view s) { return update(s.data(), s.size()); }
  std::array<std::uint8_t, 32> digest();
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t buf_len_ = 0;
  std::uint64_t total_ = 0;
};

// Asked between blocks of a long hash; true stops it with ibrflow::Cancelled.
using StopFn = std::function<bool()>;

std::string sha256_hex(std::string_view s);
// Hash of a regular file's bytes; throws std::runtime_error naming the file
// (missing, a FIFO, a device...), never blocks on or streams from one.
std::string sha256_file(const std::filesystem::path& p, const StopFn& stop = {});
// Hash of a file, or of a folder's relative file names and contents (sorted),
// so the same data hashes the same wherever it lives. In a folder, entries
// that are not regular files (FIFOs, devices, broken links) are not data and
// are left out.
std::string sha256_tree(const std::filesystem::path& p, const StopFn& stop = {});

}  // namespace ibrflow
