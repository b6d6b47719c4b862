#include "util.h"

#include "ibrflow/fsutil.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ibrflow::scene_import::detail {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string read_whole(const fs::path& file, std::uintmax_t max_bytes) {
  // Through read_file: regular files only, opened without blocking, bounded.
  try {
    return read_file(file, max_bytes);
  } catch (const std::runtime_error& e) {
    throw DataError(printable(e.what()));
  }
}

std::string range_text(long long lo, long long hi) { return std::to_string(lo) + ".." + std::to_string(hi); }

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

std::string TextFile::where(std::size_t line) const { return file_.string() + " line " + std::to_string(line); }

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
  const bool whole = r.ptr == w.data() + w.size();
  if (r.ec == std::errc::result_out_of_range && whole)
    fail(std::string(what) + " '" + printable(w) + "' is out of range (|value| <= " + num17(kMaxMagnitude) + ")");
  if (r.ec != std::errc() || !whole) fail(std::string(what) + " is not a number: '" + printable(w) + "'");
  if (!std::isfinite(v)) fail(std::string(what) + " is not finite: '" + printable(w) + "'");
  if (std::abs(v) > kMaxMagnitude)
    fail(std::string(what) + " '" + printable(w) + "' is out of range (|value| <= " + num17(kMaxMagnitude) + ")");
  return v;
}

long long Tokens::integer(const char* what) {
  return integer_in(what, std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max());
}

long long Tokens::integer_in(const char* what, long long lo, long long hi) {
  const auto w = word(what);
  long long v = 0;
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  const bool whole = r.ptr == w.data() + w.size();
  if ((r.ec != std::errc() && r.ec != std::errc::result_out_of_range) || !whole)
    fail(std::string(what) + " is not an integer: '" + printable(w) + "'");
  // Beyond long long is beyond any range asked for.
  if (r.ec == std::errc::result_out_of_range || v < lo || v > hi)
    fail(std::string(what) + " " + printable(w) + " is outside " + range_text(lo, hi));
  return v;
}

std::string_view Tokens::rest() {
  const auto r = trim(s_);
  s_ = {};
  return r;
}

namespace {

unsigned u8(char c) { return static_cast<unsigned char>(c); }
std::uint32_t be16(const char* p) { return (std::uint32_t{u8(p[0])} << 8) | u8(p[1]); }
std::uint32_t be32(const char* p) { return (be16(p) << 16) | be16(p + 2); }

// Bytes of an image, in memory or read at offsets from a file, so the same
// checks serve import with and without decoding. A file is read through a
// window: a header check touches a few KiB of it, not the whole file.
class ByteSource {
 public:
  explicit ByteSource(std::string_view whole) : whole_(whole), size_(whole.size()) {}
  explicit ByteSource(RegularFile& file) : file_(&file), size_(file.size()) {}
  std::uint64_t size() const { return size_; }
  // Up to `n` bytes at `off`, fewer at the end of the file; with `some`,
  // whatever the window holds there (at least one byte, unless at the end),
  // so a scan through the file reads each byte once.
  std::string_view at(std::uint64_t off, std::size_t n, bool some = false) {
    if (off >= size_) return {};
    n = static_cast<std::size_t>(std::min<std::uint64_t>(n, size_ - off));
    if (!file_) return whole_.substr(static_cast<std::size_t>(off), n);
    const std::size_t need = some ? 1 : n;
    if (off < win_off_ || off + need > win_off_ + win_.size()) fill(off, n);
    if (off < win_off_ || off >= win_off_ + win_.size()) return {};  // the file shrank
    return std::string_view(win_).substr(static_cast<std::size_t>(off - win_off_),
                                         std::min<std::size_t>(n, win_.size() - (off - win_off_)));
  }
  static constexpr std::size_t kWindow = 1 << 20;

 private:
  void fill(std::uint64_t off, std::size_t n) {
    win_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(std::max(n, kWindow), size_ - off)));
    win_.resize(file_->read_at(off, win_.data(), win_.size()));  // shorter if the file shrank
    win_off_ = off;
  }
  std::string_view whole_;
  RegularFile* file_ = nullptr;
  std::uint64_t size_ = 0;
  std::string win_;
  std::uint64_t win_off_ = 0;
};

struct Probe {
  std::optional<cv::Size> size;  // from the header; nullopt: decode to know
  std::string problem;           // "" unless the file is known to be broken
};

constexpr const char* kJpegCut = "is a truncated JPEG: ";

// libjpeg only warns ("Premature end of JPEG file", naming no file) and
// pads a cut-off scan with grey, so a cut file would be imported as a
// half-grey photo. A JPEG is whole when an EOI marker ends its scans; what
// follows it (motion-photo videos, maker trailers) is allowed, as libjpeg
// allows it.
Probe probe_jpeg(ByteSource& s) {
  Probe r;
  std::uint64_t pos = 2;
  auto cut = [&](const std::string& what) {
    r.problem = kJpegCut + what + " (" + std::to_string(s.size()) + " bytes)";
    return r;
  };
  for (;;) {  // header segments, up to the first scan
    const auto b = s.at(pos, 9);
    if (b.size() < 2) return cut("it ends in its header, before any image data");
    if (u8(b[0]) != 0xFF) return r;  // not a marker: the decoder says what is wrong
    const unsigned m = u8(b[1]);
    if (m == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (m == 0xD8 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // no length
      pos += 2;
      continue;
    }
    if (m == 0xD9) return r;  // EOI before any scan: the decoder refuses it
    if (b.size() < 4) return cut("it ends in its header, before any image data");
    const std::uint32_t len = be16(b.data() + 2);
    if (len < 2) return r;
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (b.size() < 9) return cut("it ends in its frame header");
      r.size = cv::Size(static_cast<int>(be16(b.data() + 7)), static_cast<int>(be16(b.data() + 5)));
    }
    pos += 2 + len;
    if (m == 0xDA) break;  // entropy-coded data follows the scan header
  }
  // Most files end in their EOI: then no need to read the data.
  if (s.size() >= pos + 2 && s.at(s.size() - 2, 2) == std::string_view("\xFF\xD9", 2)) return r;
  for (;;) {  // scans: FF 00 is a stuffed byte, FF D0..D7 a restart, FF FF fill
    const auto c = s.at(pos, ByteSource::kWindow, true);
    if (c.empty()) return cut("its image data ends without the end-of-image marker FF D9");
    const void* ff = std::memchr(c.data(), 0xFF, c.size());
    if (!ff) {
      pos += c.size();
      continue;
    }
    pos += static_cast<std::uint64_t>(static_cast<const char*>(ff) - c.data());
    const auto mk = s.at(pos, 4);
    if (mk.size() < 2) return cut("its image data ends without the end-of-image marker FF D9");
    const unsigned m = u8(mk[1]);
    if (m == 0xD9) return r;
    if (m == 0x00 || m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {
      pos += 2;
      continue;
    }
    if (m == 0xFF) {
      ++pos;
      continue;
    }
    // A segment between scans (progressive files: DHT, SOS, ...).
    if (mk.size() < 4) return cut("it ends inside a marker segment");
    const std::uint32_t len = be16(mk.data() + 2);
    if (len < 2) return r;
    pos += 2 + len;
  }
}

// libpng refuses a cut file too, but only when decoding; a header-only
// check (`ibrflow scene info`) would pass it.
Probe probe_png(ByteSource& s) {
  Probe r;
  const auto h = s.at(0, 24);
  if (h.size() < 24 || std::memcmp(h.data() + 12, "IHDR", 4) != 0) return r;
  r.size = cv::Size(static_cast<int>(std::min<std::uint32_t>(be32(h.data() + 16), INT32_MAX)),
                    static_cast<int>(std::min<std::uint32_t>(be32(h.data() + 20), INT32_MAX)));
  static constexpr char kIend[] = "\0\0\0\0IEND\xAE\x42\x60\x82";
  if (s.size() >= 12 && s.at(s.size() - 12, 12) == std::string_view(kIend, 12)) return r;
  std::uint64_t pos = 8;
  for (std::size_t chunk = 0;; ++chunk) {  // a trailer after IEND is allowed, as libpng allows it
    const auto c = s.at(pos, 8);
    if (c.size() < 8) {
      r.problem = "is a truncated PNG: it ends after " + std::to_string(chunk) + " chunks, without IEND (" +
                  std::to_string(s.size()) + " bytes)";
      return r;
    }
    if (std::memcmp(c.data() + 4, "IEND", 4) == 0) return r;
    pos += 12 + std::uint64_t{be32(c.data())};
  }
}

Probe probe(ByteSource& s) {
  const auto h = s.at(0, 8);
  if (h.size() >= 2 && u8(h[0]) == 0xFF && u8(h[1]) == 0xD8) return probe_jpeg(s);
  if (h == std::string_view("\x89PNG\r\n\x1A\n", 8)) return probe_png(s);
  return {};
}

std::string quoted_image(const fs::path& file) { return "image '" + printable(file.string()) + "'"; }

// Empty, or why `file` cannot be an image: "not found", "is a FIFO, not a
// regular file", "is 3.0 GiB, more than ...". Never opens the file.
std::string image_file_problem(const fs::path& file) {
  std::string p = regular_file_problem(file, kMaxImageBytes);
  if (p.rfind("does not exist", 0) == 0) p = "not found" + p.substr(14);
  return p;
}

cv::Mat decode(const std::string& bytes, const fs::path& file, const std::string& where) {
  cv::Mat m;
  try {
    // Orientation tags are ignored: COLMAP and Bundler calibrated the stored pixels.
    m = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())),
                     cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    throw DataError(where + ": cannot read " + quoted_image(file) + ": " + e.what());
  }
  if (m.empty()) throw DataError(where + ": cannot read " + quoted_image(file) + " (not an image OpenCV decodes)");
  return m;
}

std::string read_image_bytes(const fs::path& file, const std::string& where) {
  if (const std::string p = image_file_problem(file); !p.empty())
    throw DataError(where + ": " + quoted_image(file) + " " + p);
  try {
    return read_file(file, kMaxImageBytes);
  } catch (const std::runtime_error& e) {
    throw DataError(where + ": " + printable(e.what()));
  }
}

}  // namespace

std::string image_bytes_problem(std::string_view bytes) {
  ByteSource s(bytes);
  return probe(s).problem;
}

cv::Size image_size(const fs::path& file, const std::string& where) {
  if (const std::string p = image_file_problem(file); !p.empty())
    throw DataError(where + ": " + quoted_image(file) + " " + p);
  Probe pr;
  try {
    // RegularFile refuses a FIFO or device swapped in after the check above.
    RegularFile f(file, kMaxImageBytes);
    ByteSource s(f);
    pr = probe(s);
  } catch (const std::runtime_error& e) {
    throw DataError(where + ": " + quoted_image(file) + ": " + printable(e.what()));
  }
  if (!pr.problem.empty()) throw DataError(where + ": " + quoted_image(file) + " " + pr.problem);
  if (pr.size && pr.size->width > 0 && pr.size->height > 0) return *pr.size;
  return decode(read_image_bytes(file, where), file, where).size();
}

cv::Mat read_image(const fs::path& file, const std::string& where) {
  const std::string bytes = read_image_bytes(file, where);
  if (const std::string p = image_bytes_problem(bytes); !p.empty())
    throw DataError(where + ": " + quoted_image(file) + " " + p);
  return decode(bytes, file, where);
}

std::string kind_of(const fs::path& p) {
  std::error_code ec;
  switch (fs::status(p, ec).type()) {
    case fs::file_type::not_found:
      return "nothing (it does not exist)";
    case fs::file_type::regular:
      return "a regular file";
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::character:
      return "a character device";
    case fs::file_type::block:
      return "a block device";
    case fs::file_type::socket:
      return "a socket";
    default:
      return ec ? "unreadable (" + ec.message() + ")" : "a special file";
  }
}

void check_images_dir(const fs::path& dir) {
  std::error_code ec;
  if (dir.empty() || fs::is_directory(dir, ec)) return;
  if (!fs::exists(dir, ec)) throw DataError("images folder '" + printable(dir.string()) + "' does not exist");
  throw DataError("images folder '" + printable(dir.string()) + "' is " + kind_of(dir) + ", not a folder");
}

fs::path first_existing(const std::vector<fs::path>& c) {
  std::error_code ec;
  for (const auto& p : c)
    if (fs::is_regular_file(p, ec)) return p;
  for (const auto& p : c)
    if (fs::exists(p, ec)) return p;
  return c.empty() ? fs::path() : c.front();
}

std::string num17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

BinaryReader::BinaryReader(const fs::path& file) : file_(file), data_(read_whole(file)), context_(file.string()) {}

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
  if (std::abs(v) > kMaxMagnitude)
    throw DataError(context_ + ": " + field + " " + num17(v) + " is out of range (|value| <= " + num17(kMaxMagnitude) +
                    ")");
  return v;
}

void BinaryReader::out_of_range(const char* field, const std::string& v, long long lo, long long hi) const {
  throw DataError(context_ + ": " + field + " " + v + " is outside " + range_text(lo, hi));
}

std::uint64_t BinaryReader::count(std::uint64_t size, const char* field) {
  const auto n = get<std::uint64_t>(field);
  need(n, size, field);
  return n;
}

std::string BinaryReader::cstring(const char* field) {
  const auto end = data_.find('\0', pos_);
  if (end == std::string::npos)
    throw DataError(context_ + " " + field + ": truncated file: no terminating NUL after byte " + std::to_string(pos_) +
                    " of " + std::to_string(data_.size()));
  std::string s = data_.substr(pos_, end - pos_);
  pos_ = end + 1;
  return s;
}

}  // namespace ibrflow::scene_import::detail
