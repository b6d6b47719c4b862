// NumPy .npy files (format 1.0, little endian, C order), so arrays written by
// nodes open with numpy.load and arrays from Python open here.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow {
class RegularFile;
}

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

// A .npy file's header, and its rows (along the first axis) read in ranges:
// a reader that scans a large table block by block never holds it whole (a
// 1,000-view scene's tracks are 400 MB, read by every chunk of a per-view
// node). Throws DataError naming the file as read_npy does.
class NpyReader {
 public:
  explicit NpyReader(const std::filesystem::path& file);
  ~NpyReader();
  NpyReader(const NpyReader&) = delete;
  NpyReader& operator=(const NpyReader&) = delete;
  const std::string& dtype() const { return dtype_; }
  const std::vector<std::size_t>& shape() const { return shape_; }
  std::size_t count() const;                            // items: the product of the shape
  std::size_t rows() const { return rows_; }            // shape[0] (1 for a scalar)
  std::size_t row_bytes() const { return row_bytes_; }  // item size x the other axes
  // Rows [first, first + n) into `out` (n * row_bytes() bytes).
  void read_rows(std::size_t first, std::size_t n, void* out);

 private:
  std::filesystem::path file_;
  std::unique_ptr<RegularFile> f_;
  std::string dtype_;
  std::vector<std::size_t> shape_;
  std::size_t rows_ = 0, row_bytes_ = 0, data_offset_ = 0;
};

}  // namespace ibrflow::data
