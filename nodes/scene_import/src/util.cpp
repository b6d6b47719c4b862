#include "util.h"

#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace ibrflow::scene_import::detail {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string read_whole(const fs::path& file) {
  // Sized up front: growing a stream buffer copies a 100 MB model many times over.
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) throw DataError("cannot read '" + file.string() + "'");
  const std::streamoff n = in.tellg();
  if (n < 0) throw DataError("cannot read '" + file.string() + "'");
  std::string s(static_cast<std::size_t>(n), '\0');
  in.seekg(0);
  if (!in.read(s.data(), n)) throw DataError("cannot read '" + file.string() + "'");
  return s;
}

TextFile::TextFile(const fs::path& file) : file_(file), text_(read_whole(file)) {}

bool TextFile::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  auto end = text_.find('\n', pos_);
  if (end == std::string::npos) end = text_.size();
  line = std::string_view(text_).substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos_ = end + 1;
  ++line_;
  return true;
}

bool TextFile::next_data(std::string_view& line) {
  while (next(line)) {
    const auto t = trim(line);
    if (!t.empty() && t[0] != '#') {
      line = t;
      return true;
    }
  }
  return false;
}

std::string TextFile::where(std::size_t line) const {
  return file_.string() + " line " + std::to_string(line);
}

bool Tokens::done() {
  s_ = trim(s_);
  return s_.empty();
}

std::string_view Tokens::word(const char* what) {
  if (done()) fail(std::string("expected ") + what + ", the line ends");
  const auto e = s_.find_first_of(" \t");
  const auto w = s_.substr(0, e);
  s_ = e == std::string_view::npos ? std::string_view{} : s_.substr(e);
  return w;
}

double Tokens::real(const char* what) {
  const auto w = word(what);
  double v = 0;
  const char* b = w.data();
  if (!w.empty() && *b == '+') ++b;  // from_chars refuses a leading '+', COLMAP writes none but people do
  const auto r = std::from_chars(b, w.data() + w.size(), v);
  if (r.ec != std::errc() || r.ptr != w.data() + w.size())
    fail(std::string(what) + " is not a number: '" + std::string(w) + "'");
  if (!std::isfinite(v)) fail(std::string(what) + " is not finite: '" + std::string(w) + "'");
  return v;
}

long long Tokens::integer(const char* what) {
  const auto w = word(what);
  long long v = 0;
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  if (r.ec != std::errc() || r.ptr != w.data() + w.size())
    fail(std::string(what) + " is not an integer: '" + std::string(w) + "'");
  return v;
}

std::string_view Tokens::rest() {
  const auto r = trim(s_);
  s_ = {};
  return r;
}

namespace {

std::uint32_t be16(const unsigned char* p) { return (std::uint32_t{p[0]} << 8) | p[1]; }
std::uint32_t be32(const unsigned char* p) { return (be16(p) << 16) | be16(p + 2); }

std::optional<cv::Size> jpeg_size(std::ifstream& in) {
  unsigned char b[8];
  for (;;) {
    int c = in.get();
    if (c != 0xFF) return std::nullopt;
    while (c == 0xFF) c = in.get();  // fill bytes
    if (c == EOF) return std::nullopt;
    const int m = c;
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) continue;  // no length
    if (!in.read(reinterpret_cast<char*>(b), 2)) return std::nullopt;
    const std::uint32_t len = be16(b);
    if (len < 2) return std::nullopt;
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (!in.read(reinterpret_cast<char*>(b), 5)) return std::nullopt;
      return cv::Size(static_cast<int>(be16(b + 3)), static_cast<int>(be16(b + 1)));
    }
    in.seekg(len - 2, std::ios::cur);
    if (!in) return std::nullopt;
  }
}

}  // namespace

std::optional<cv::Size> image_header_size(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char h[24];
  if (!in.read(reinterpret_cast<char*>(h), 2)) return std::nullopt;
  if (h[0] == 0xFF && h[1] == 0xD8) return jpeg_size(in);
  static constexpr std::array<unsigned char, 8> kPng{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (!in.read(reinterpret_cast<char*>(h + 2), 22)) return std::nullopt;
  if (std::equal(kPng.begin(), kPng.end(), h) && std::memcmp(h + 12, "IHDR", 4) == 0)
    return cv::Size(static_cast<int>(be32(h + 16)), static_cast<int>(be32(h + 20)));
  return std::nullopt;
}

cv::Size image_size(const fs::path& file, const std::string& where) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw DataError(where + ": image '" + file.string() + "' not found");
  if (auto s = image_header_size(file); s && s->width > 0 && s->height > 0) return *s;
  const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  if (m.empty()) throw DataError(where + ": cannot read image '" + file.string() + "'");
  return m.size();
}

fs::path first_existing(const std::vector<fs::path>& c) {
  std::error_code ec;
  for (const auto& p : c)
    if (fs::is_regular_file(p, ec)) return p;
  return c.empty() ? fs::path() : c.front();
}

std::string num17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

BinaryReader::BinaryReader(const fs::path& file)
    : file_(file), data_(read_whole(file)), context_(file.string()) {}

void BinaryReader::record(std::size_t n, const std::string& what) {
  context_ = file_.string() + " record " + std::to_string(n) + (what.empty() ? "" : " (" + what + ")");
}

void BinaryReader::truncated(std::uint64_t count, std::uint64_t size, const char* field) const {
  const std::uint64_t left = data_.size() - pos_;
  throw DataError(context_ + " " + field + ": truncated file: needs " +
                  (count > (UINT64_MAX / size) ? std::string("more") : std::to_string(count * size)) +
                  " bytes at byte " + std::to_string(pos_) + ", only " + std::to_string(left) + " left of " +
                  std::to_string(data_.size()));
}

double BinaryReader::real(const char* field) {
  const double v = get<double>(field);
  if (!std::isfinite(v)) throw DataError(context_ + ": " + field + " is not finite (" + std::to_string(v) + ")");
  return v;
}

std::uint64_t BinaryReader::count(std::uint64_t size, const char* field) {
  const auto n = get<std::uint64_t>(field);
  need(n, size, field);
  return n;
}

std::string BinaryReader::cstring(const char* field) {
  const auto end = data_.find('\0', pos_);
  if (end == std::string::npos)
    throw DataError(context_ + " " + field + ": truncated file: no terminating NUL after byte " +
                    std::to_string(pos_) + " of " + std::to_string(data_.size()));
  std::string s = data_.substr(pos_, end - pos_);
  pos_ = end + 1;
  return s;
}

}  // namespace ibrflow::scene_import::detail
