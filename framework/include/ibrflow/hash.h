// SHA-256 (FIPS 180-4), for cache keys and artifact checksums.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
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

std::string sha256_hex(std::string_view s);
// Hash of a file's bytes; throws std::runtime_error naming the file.
std::string sha256_file(const std::filesystem::path& p);
// Hash of a file, or of a folder's relative file names and contents (sorted),
// so the same data hashes the same wherever it lives.
std::string sha256_tree(const std::filesystem::path& p);

}  // namespace ibrflow
