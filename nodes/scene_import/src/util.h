// Pieces the importers share: line-by-line text parsing with file/line in
// every error, image sizes from file headers, number formatting.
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
#include <vector>

namespace ibrflow::scene_import::detail {

namespace fs = std::filesystem;
using data::DataError;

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
  // Finite doubles only: NaN/inf are refused as bad input.
  double real(const char* what);
  long long integer(const char* what);
  std::string_view rest();  // the rest of the line, trimmed
  [[noreturn]] void fail(const std::string& what) const { f_.fail(what); }

 private:
  std::string_view s_;
  const TextFile& f_;
};

std::string_view trim(std::string_view s);
// The whole file; DataError "cannot read '<file>'".
std::string read_whole(const fs::path& file);

// Width and height from a PNG or JPEG header without decoding; nullopt for
// other formats or a header that cannot be read.
std::optional<cv::Size> image_header_size(const fs::path& file);
// Header size, else decodes the file; throws DataError "<where>: ..." when
// the file is missing or unreadable.
cv::Size image_size(const fs::path& file, const std::string& where);
// The first candidate that is a regular file, else the first candidate.
fs::path first_existing(const std::vector<fs::path>& candidates);

// %.17g: doubles round-trip through text.
std::string num17(double v);

// A binary file read whole. Errors name the file, the record set by
// record() and the field: "<file> record 3 (image 7) name: truncated file: ...".
// Messages are built only on failure: a model has millions of fields.
class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& file);
  // Names what follows, for messages: "<file> record N" (+ `what`).
  void record(std::size_t n, const std::string& what = {});
  const std::string& context() const { return context_; }
  template <class T> T get(const char* field) {
    T v;
    need(1, sizeof(T), field);
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  double real(const char* field);  // refuses NaN and inf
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
  [[noreturn]] void truncated(std::uint64_t count, std::uint64_t size, const char* field) const;
  fs::path file_;
  std::string data_;
  std::size_t pos_ = 0;
  std::string context_;
};

}  // namespace ibrflow::scene_import::detail
