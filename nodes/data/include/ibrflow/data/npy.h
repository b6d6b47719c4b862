// NumPy .npy files (format 1.0, little endian, C order), so arrays written by
// nodes open with numpy.load and arrays from Python open here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::data {

struct NpyArray {
  std::string dtype;  // "<f4", "<f8", "<i4", "<u1", ...
  std::vector<std::size_t> shape;
  std::vector<std::uint8_t> bytes;  // raw little-endian data
  std::size_t count() const;
  template <class T>
  const T* as() const {
    return reinterpret_cast<const T*>(bytes.data());
  }
};

template <class T>
std::string npy_dtype();
template <>
inline std::string npy_dtype<float>() {
  return "<f4";
}
template <>
inline std::string npy_dtype<double>() {
  return "<f8";
}
template <>
inline std::string npy_dtype<std::int32_t>() {
  return "<i4";
}
template <>
inline std::string npy_dtype<std::uint8_t>() {
  return "|u1";
}
template <>
inline std::string npy_dtype<std::uint16_t>() {
  return "<u2";
}

void write_npy(const std::filesystem::path& file, const std::string& dtype, const std::vector<std::size_t>& shape,
               const void* data, std::size_t bytes);
template <class T>
void write_npy(const std::filesystem::path& file, const std::vector<std::size_t>& shape, const T* data) {
  std::size_t n = 1;
  for (auto s : shape) n *= s;
  write_npy(file, npy_dtype<T>(), shape, data, n * sizeof(T));
}

// Throws DataError naming the file on a truncated or unsupported file.
NpyArray read_npy(const std::filesystem::path& file);

}  // namespace ibrflow::data
