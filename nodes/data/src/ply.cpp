#include "ply.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/fsutil.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace ibrflow::data {
namespace {

template <class T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

template <class T>
T get(const std::string& s, std::size_t& off) {
  T v;
  std::memcpy(&v, s.data() + off, sizeof(T));
  off += sizeof(T);
  return v;
}

std::string name_of(const std::filesystem::path& f) { return "'" + printable(f.string()) + "'"; }

// Regular files only, opened without blocking, at most 4 GiB; DataError like
// every other problem with the file.
std::string read_ply(const std::filesystem::path& f) {
  try {
    return read_file(f);
  } catch (const std::runtime_error& e) {
    throw DataError(printable(e.what()));
  }
}

// Checks the header is exactly `expected` and returns where the data starts.
// Counts are parsed strictly (a count that is not a number used to read as 0).
std::size_t check_header(const std::string& s, const std::string& expected_prefix, const std::filesystem::path& f,
                         std::vector<std::uint64_t>& counts) {
  const auto end = s.find("end_header\n");
  if (s.rfind("ply\n", 0) != 0 || end == std::string::npos) throw DataError(name_of(f) + ": not a PLY file");
  std::string_view head(s.data(), end);
  std::string got;
  while (!head.empty()) {
    const auto nl = head.find('\n');
    const std::string_view line = head.substr(0, nl);
    head = nl == std::string_view::npos ? std::string_view{} : head.substr(nl + 1);
    if (line.rfind("comment", 0) == 0) continue;
    if (line.rfind("element ", 0) == 0) {
      const auto sp = line.find(' ', 8);
      const std::string_view name = line.substr(8, sp == std::string_view::npos ? sp : sp - 8);
      const std::string_view num = sp == std::string_view::npos ? std::string_view{} : line.substr(sp + 1);
      std::uint64_t n = 0;
      const auto r = std::from_chars(num.data(), num.data() + num.size(), n);
      if (num.empty() || r.ec != std::errc() || r.ptr != num.data() + num.size())
        throw DataError(name_of(f) + ": PLY element '" + printable(name) + "' has count '" + printable(num) +
                        "', not a number");
      counts.push_back(n);
      got += "element " + std::string(name) + "\n";
    } else {
      got += std::string(line) + "\n";
    }
  }
  if (got != expected_prefix)
    throw DataError(name_of(f) + ": unexpected PLY layout (ibrflow writes and reads its own layout)");
  return end + std::strlen("end_header\n");
}

// Refuses `n` records of `size` bytes unless they fit in what is left after
// `off`, so a corrupt count never makes us allocate before reading.
void need(const std::string& s, std::size_t off, std::uint64_t n, std::uint64_t size, const char* what,
          const std::filesystem::path& f) {
  const std::uint64_t left = s.size() - off;
  if (n > left / size)
    throw DataError(name_of(f) + ": truncated: the header says " + std::to_string(n) + " " + what + " of " +
                    std::to_string(size) + " bytes, only " + std::to_string(left) + " bytes follow it");
}

void expect_end(const std::string& s, std::size_t off, const std::filesystem::path& f) {
  if (off != s.size())
    throw DataError(name_of(f) + ": " + std::to_string(s.size() - off) + " unexpected bytes after the data");
}

const char* kPointsHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex\nproperty double x\nproperty double y\n"
    "property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
    "property float error\n";
const char* kMeshHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex\nproperty double x\nproperty double y\n"
    "property double z\nelement face\nproperty list uchar int vertex_indices\n";

}  // namespace

void write_points_ply(const std::filesystem::path& file, const std::vector<ScenePoint>& pts) {
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(pts.size()) +
                  "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\n"
                  "property uchar green\nproperty uchar blue\nproperty float error\nend_header\n";
  s.reserve(s.size() + pts.size() * 31);
  for (const auto& p : pts) {
    put(s, p.X.x()), put(s, p.X.y()), put(s, p.X.z());
    put(s, p.rgb[0]), put(s, p.rgb[1]), put(s, p.rgb[2]);
    put(s, static_cast<float>(p.error));
  }
  write_file_atomic(file, s, false);
}

std::vector<ScenePoint> read_points_ply(const std::filesystem::path& file) {
  const std::string s = read_ply(file);
  std::vector<std::uint64_t> counts;
  std::size_t off = check_header(s, kPointsHeader, file, counts);
  const std::uint64_t n = counts.at(0);
  need(s, off, n, 31, "points", file);
  std::vector<ScenePoint> pts(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    auto& p = pts[i];
    p.X.x() = get<double>(s, off), p.X.y() = get<double>(s, off), p.X.z() = get<double>(s, off);
    p.rgb[0] = get<std::uint8_t>(s, off), p.rgb[1] = get<std::uint8_t>(s, off), p.rgb[2] = get<std::uint8_t>(s, off);
    p.error = get<float>(s, off);
    if (!p.X.allFinite() || !std::isfinite(p.error))
      throw DataError(name_of(file) + ": point " + std::to_string(i) + (p.X.allFinite() ? " error" : " position") +
                      " is not finite");
  }
  expect_end(s, off, file);
  return pts;
}

void write_mesh_ply(const std::filesystem::path& file, const TriMesh& m) {
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(m.vertices.size()) +
                  "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
                  std::to_string(m.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) put(s, v.x()), put(s, v.y()), put(s, v.z());
  for (const auto& f : m.faces) put(s, std::uint8_t{3}), put(s, f.x()), put(s, f.y()), put(s, f.z());
  write_file_atomic(file, s, false);
}

TriMesh read_mesh_ply(const std::filesystem::path& file) {
  const std::string s = read_ply(file);
  std::vector<std::uint64_t> counts;
  std::size_t off = check_header(s, kMeshHeader, file, counts);
  const std::uint64_t nv = counts.at(0), nf = counts.at(1);
  need(s, off, nv, 24, "vertices", file);
  need(s, off + nv * 24, nf, 13, "faces", file);
  TriMesh m;
  m.vertices.resize(static_cast<std::size_t>(nv));
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    auto& v = m.vertices[i];
    v.x() = get<double>(s, off), v.y() = get<double>(s, off), v.z() = get<double>(s, off);
    if (!v.allFinite()) throw DataError(name_of(file) + ": vertex " + std::to_string(i) + " is not finite");
  }
  m.faces.resize(static_cast<std::size_t>(nf));
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    if (get<std::uint8_t>(s, off) != 3)
      throw DataError(name_of(file) + ": face " + std::to_string(i) + " is not a triangle");
    auto& f = m.faces[i];
    f.x() = get<int>(s, off), f.y() = get<int>(s, off), f.z() = get<int>(s, off);
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<std::uint64_t>(f[k]) >= nv)
        throw DataError(name_of(file) + ": face " + std::to_string(i) + " names vertex " + std::to_string(f[k]) +
                        " (there are " + std::to_string(nv) + ")");
  }
  expect_end(s, off, file);
  return m;
}

}  // namespace ibrflow::data
