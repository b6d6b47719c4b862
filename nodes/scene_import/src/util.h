// Pieces the importers share: line-by-line text parsing with file/line in
// every error, bounds on every number read, image sizes from file headers
// and checks that an image file is whole, number formatting.
#pragma once

#include "ibrflow/data/image_set.h"  // DataError

#include <opencv2/core.hpp>

#include <charconv>
#include <cstring>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace ibrflow::scene_import::detail {

namespace fs = std::filesystem;
using data::DataError;

// Bounds on what the importers accept, so that a corrupt file is refused by
// name rather than wrapping, overflowing or printing inf further on.
//
// Any real number read (coordinates, translations, camera parameters,
// pixels, errors): |v| <= 1e12. A world 1e6 units away (tests/extremes)
// measured in millimetres is 1e9; squares (1e24) and products of two stay
// finite; beyond 1e12 doubles are spaced by more than 1e-4.
inline constexpr double kMaxMagnitude = 1e12;
// Image width and height: 1..2^20 (a million pixels a side; more than any
// camera or stitched panorama, and width * height stays far below 2^63).
inline constexpr long long kMaxImageSide = 1 << 20;
// Camera, image and track ids and indices are kept as int: 0..2^31-1.
inline constexpr long long kMaxId = 2147483647;
// Image files are read whole to be checked and decoded; OpenCV takes at
// most 2^31-1 bytes, and no camera writes a file of a gigabyte.
inline constexpr std::uintmax_t kMaxImageBytes = std::uintmax_t(1) << 30;

// "lo..hi", for messages.
std::string range_text(long long lo, long long hi);
// `v` for messages: %.17g.
std::string num17(double v);

// A text file read whole and handed out line by line, so every error can say
// "file line N".
class TextFile {
 public:
  explicit TextFile(const fs::path& file);
  // Next line (without '\r\n'); false at the end.
  bool next(std::string_view& line);
  // Next line that is neither blank nor a '#' comment.
  bool next_data(std::string_view& line);
  std::size_t line_no() const { return line_; }
  const fs::path& file() const { return file_; }
  std::string where() const { return where(line_); }
  std::string where(std::size_t line) const;
  [[noreturn]] void fail(const std::string& what) const { throw DataError(where() + ": " + what); }

 private:
  fs::path file_;
  std::string text_;
  std::size_t pos_ = 0, line_ = 0;
};

// Whitespace-separated tokens of one line, each parsed strictly; errors name
// the line and which field was wrong.
class Tokens {
 public:
  Tokens(std::string_view line, const TextFile& f) : s_(line), f_(f) {}
  bool done();  // only whitespace left
  std::string_view word(const char* what);
  // Finite doubles of magnitude <= kMaxMagnitude only.
  double real(const char* what);
  long long integer(const char* what);
  // An integer in lo..hi, else "<what> <value> is outside lo..hi".
  long long integer_in(const char* what, long long lo, long long hi);
  std::string_view rest();  // the rest of the line, trimmed
  [[noreturn]] void fail(const std::string& what) const { f_.fail(what); }

 private:
  std::string_view s_;
  const TextFile& f_;
};

std::string_view trim(std::string_view s);
// The whole file, which must be a regular file of at most `max_bytes`
// (never blocks on a FIFO, never streams a device); DataError
// "cannot read '<file>': is a FIFO, not a regular file".
std::string read_whole(const fs::path& file, std::uintmax_t max_bytes = std::uintmax_t(4) << 30);

// Size from the PNG or JPEG header, else by decoding; checks the file is a
// regular file and, for PNG and JPEG, that it is whole (ends in IEND / has
// its EOI marker). Throws DataError "<where>: image '<file>' ..." naming
// what is wrong: "not found", "is a FIFO, not a regular file", "is a
// truncated JPEG: ...".
cv::Size image_size(const fs::path& file, const std::string& where);
// The image decoded by OpenCV (BGR 8-bit, orientation tags ignored) after
// the same checks as image_size().
cv::Mat read_image(const fs::path& file, const std::string& where);
// Empty when `bytes` hold a whole PNG or JPEG, or another format (left to
// the decoder); else what is wrong: "is a truncated JPEG: ...". The check
// read_image() runs (and the image fuzz target).
std::string image_bytes_problem(std::string_view bytes);
// The first candidate that is a regular file, else the first that exists
// (so a FIFO or folder of that name is reported as such), else the first.
fs::path first_existing(const std::vector<fs::path>& candidates);
// Throws DataError "images folder '<dir>' does not exist" / "... is a FIFO,
// not a folder" unless `dir` (the user's images option) is a folder.
void check_images_dir(const fs::path& dir);
// "a FIFO", "a character device", "a folder", ... (symlinks followed), for
// messages about a path that is not what was expected.
std::string kind_of(const fs::path& p);

// A binary file read whole. Errors name the file, the record set by
// record() and the field: "<file> record 3 (image 7) name: truncated file: ...".
// Messages are built only on failure: a model has millions of fields.
class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& file);
  // Names what follows, for messages: "<file> record N" (+ `what`).
  void record(std::size_t n, const std::string& what = {});
  const std::string& context() const { return context_; }
  template <class T>
  T get(const char* field) {
    T v;
    need(1, sizeof(T), field);
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  double real(const char* field);  // refuses NaN, inf and |v| > kMaxMagnitude
  // An integer of type T, refused unless in lo..hi: "<context>: <field> <v>
  // is outside lo..hi".
  template <class T>
  T get_in(const char* field, long long lo, long long hi) {
    const T v = get<T>(field);
    if (!in_range(v, lo, hi)) out_of_range(field, std::to_string(v), lo, hi);
    return v;
  }
  std::string cstring(const char* field);  // NUL-terminated
  // A count of items of `size` bytes, refused when they cannot fit in what
  // is left, so a corrupt count never makes us allocate gigabytes.
  std::uint64_t count(std::uint64_t size, const char* field);
  void need(std::uint64_t count, std::uint64_t size, const char* field) const {
    if (size != 0 && count > (data_.size() - pos_) / size) truncated(count, size, field);
  }
  std::size_t left() const { return data_.size() - pos_; }
  const fs::path& file() const { return file_; }

 private:
  template <class T>
  static bool in_range(T v, long long lo, long long hi) {
    if constexpr (std::is_unsigned_v<T>) {
      const unsigned long long u = v;  // lo and hi are never negative for unsigned fields
      return u >= static_cast<unsigned long long>(lo) && u <= static_cast<unsigned long long>(hi);
    } else {
      return v >= lo && v <= hi;
    }
  }
  [[noreturn]] void out_of_range(const char* field, const std::string& v, long long lo, long long hi) const;
  [[noreturn]] void truncated(std::uint64_t count, std::uint64_t size, const char* field) const;
  fs::path file_;
  std::string data_;
  std::size_t pos_ = 0;
  std::string context_;
};

}  // namespace ibrflow::scene_import::detail
