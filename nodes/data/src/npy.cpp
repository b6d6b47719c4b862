#include "ibrflow/data/npy.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/fsutil.h"

#include <algorithm>
#include <memory>
#include <cstring>

namespace ibrflow::data {

namespace {
std::size_t product(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}
}  // namespace

std::size_t NpyArray::count() const { return product(shape); }

namespace {
std::size_t item_size(const std::string& dtype, const std::filesystem::path& f) {
  if (dtype.size() < 3 || (dtype[0] != '<' && dtype[0] != '|'))
    throw DataError("'" + f.string() + "': unsupported dtype '" + dtype + "' (little endian only)");
  return static_cast<std::size_t>(std::stoul(dtype.substr(2)));
}
}  // namespace

void write_npy(const std::filesystem::path& file, const std::string& dtype, const std::vector<std::size_t>& shape,
               const void* data, std::size_t bytes) {
  std::string sh = "(";
  for (std::size_t i = 0; i < shape.size(); ++i)
    sh += std::to_string(shape[i]) + (shape.size() == 1 ? "," : (i + 1 < shape.size() ? ", " : ""));
  sh += ")";
  std::string header = "{'descr': '" + dtype + "', 'fortran_order': False, 'shape': " + sh + ", }";
  // Pad so that the data starts on a 64-byte boundary, ending in '\n'.
  const std::size_t pre = 10;
  std::size_t total = pre + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  const auto hl = static_cast<std::uint16_t>(header.size());
  out += static_cast<char>(hl & 0xff);
  out += static_cast<char>(hl >> 8);
  out += header;
  out.append(static_cast<const char*>(data), bytes);
  write_file_atomic(file, out, false);
}

NpyReader::NpyReader(const std::filesystem::path& file) : file_(file), f_(std::make_unique<RegularFile>(file)) {
  RegularFile& f = *f_;
  const std::size_t size = static_cast<std::size_t>(f.size());
  std::string s(std::min<std::size_t>(size, 12), '\0');
  s.resize(f.read_at(0, s.data(), s.size()));
  auto bad = [&](const std::string& why) { return DataError("'" + file.string() + "': " + why); };
  if (s.size() < 10 || s.compare(0, 6, "\x93NUMPY") != 0) throw bad("not a .npy file");
  const int major = static_cast<unsigned char>(s[6]);
  std::size_t hlen, off;
  if (major == 1) {
    hlen = static_cast<unsigned char>(s[8]) | (static_cast<std::size_t>(static_cast<unsigned char>(s[9])) << 8);
    off = 10;
  } else if (major == 2 || major == 3) {
    if (s.size() < 12) throw bad("truncated header");
    hlen = 0;
    for (int i = 0; i < 4; ++i) hlen |= static_cast<std::size_t>(static_cast<unsigned char>(s[8 + i])) << (8 * i);
    off = 12;
  } else {
    throw bad("unsupported .npy version " + std::to_string(major));
  }
  if (size < off + hlen) throw bad("truncated header");
  std::string h(hlen, '\0');
  if (f.read_at(off, h.data(), hlen) != hlen) throw bad("truncated header");
  auto field = [&](const std::string& key) {
    const auto p = h.find("'" + key + "'");
    if (p == std::string::npos) throw bad("header has no '" + key + "'");
    return h.substr(h.find(':', p) + 1);
  };
  {
    std::string d = field("descr");
    const auto q1 = d.find('\''), q2 = d.find('\'', q1 + 1);
    if (q1 == std::string::npos || q2 == std::string::npos) throw bad("malformed descr");
    dtype_ = d.substr(q1 + 1, q2 - q1 - 1);
  }
  if (field("fortran_order").find("True") < field("fortran_order").find(','))
    throw bad("Fortran order is not supported");
  {
    std::string sh = field("shape");
    const auto b = sh.find('('), e = sh.find(')');
    if (b == std::string::npos || e == std::string::npos) throw bad("malformed shape");
    std::string in = sh.substr(b + 1, e - b - 1);
    std::size_t pos = 0;
    while (pos < in.size()) {
      while (pos < in.size() && (in[pos] == ' ' || in[pos] == ',')) ++pos;
      if (pos >= in.size()) break;
      std::size_t used = 0;
      shape_.push_back(std::stoull(in.substr(pos), &used));
      pos += used;
    }
  }
  row_bytes_ = item_size(dtype_, file);
  for (std::size_t k = 1; k < shape_.size(); ++k) row_bytes_ *= shape_[k];
  rows_ = shape_.empty() ? 1 : shape_[0];
  const std::size_t need = count() * item_size(dtype_, file);
  data_offset_ = off + hlen;
  if (size - data_offset_ < need)
    throw bad("truncated data: " + std::to_string(size - data_offset_) + " bytes, need " + std::to_string(need));
}

NpyReader::~NpyReader() = default;

std::size_t NpyReader::count() const { return product(shape_); }

void NpyReader::read_rows(std::size_t first, std::size_t n, void* out) {
  if (first > rows_ || n > rows_ - first)
    throw DataError("'" + file_.string() + "': rows [" + std::to_string(first) + ", " + std::to_string(first + n) +
                    ") asked of " + std::to_string(rows_));
  const std::size_t bytes = n * row_bytes_;
  if (const std::size_t got = f_->read_at(data_offset_ + first * row_bytes_, out, bytes); got != bytes)
    throw DataError("'" + file_.string() + "': truncated data: " + std::to_string(got) + " bytes of rows " +
                    std::to_string(first) + "-" + std::to_string(first + n) + ", need " + std::to_string(bytes));
}

NpyArray read_npy(const std::filesystem::path& file) {
  // The header first, then the data straight into the array: a whole file
  // read then copied held a 400 MB table (a 1,000-view scene's tracks) twice.
  NpyReader r(file);
  NpyArray a;
  a.dtype = r.dtype();
  a.shape = r.shape();
  a.bytes.resize(r.rows() * r.row_bytes());
  r.read_rows(0, r.rows(), a.bytes.data());
  return a;
}

}  // namespace ibrflow::data
