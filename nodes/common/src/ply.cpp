#include "ply.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/fsutil.h"

#include <cstring>
#include <sstream>

namespace ibrflow::data {
namespace {

template <class T> void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

template <class T> T get(const std::string& s, std::size_t& off) {
  T v;
  std::memcpy(&v, s.data() + off, sizeof(T));
  off += sizeof(T);
  return v;
}

// Checks the header is exactly `expected` and returns where the data starts.
std::size_t check_header(const std::string& s, const std::string& expected_prefix,
                         const std::filesystem::path& f, std::vector<std::size_t>& counts) {
  const auto end = s.find("end_header\n");
  if (s.rfind("ply\n", 0) != 0 || end == std::string::npos)
    throw DataError("'" + f.string() + "': not a PLY file");
  std::istringstream in(s.substr(0, end));
  std::string line, got;
  while (std::getline(in, line)) {
    if (line.rfind("comment", 0) == 0) continue;
    if (line.rfind("element ", 0) == 0) {
      std::istringstream l(line);
      std::string e, name;
      std::size_t n = 0;
      l >> e >> name >> n;
      counts.push_back(n);
      got += "element " + name + "\n";
    } else {
      got += line + "\n";
    }
  }
  if (got != expected_prefix)
    throw DataError("'" + f.string() + "': unexpected PLY layout (ibrflow writes and reads its own layout)");
  return end + std::strlen("end_header\n");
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
  const std::string s = read_file(file);
  std::vector<std::size_t> counts;
  std::size_t off = check_header(s, kPointsHeader, file, counts);
  const std::size_t n = counts.at(0);
  if ((s.size() - off) / 31 < n) throw DataError("'" + file.string() + "': truncated after " + std::to_string((s.size() - off) / 31) + " of " + std::to_string(n) + " points");
  std::vector<ScenePoint> pts(n);
  for (auto& p : pts) {
    p.X.x() = get<double>(s, off), p.X.y() = get<double>(s, off), p.X.z() = get<double>(s, off);
    p.rgb[0] = get<std::uint8_t>(s, off), p.rgb[1] = get<std::uint8_t>(s, off), p.rgb[2] = get<std::uint8_t>(s, off);
    p.error = get<float>(s, off);
  }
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
  const std::string s = read_file(file);
  std::vector<std::size_t> counts;
  std::size_t off = check_header(s, kMeshHeader, file, counts);
  const std::size_t nv = counts.at(0), nf = counts.at(1);
  if (s.size() - off < nv * 24 + nf * 13) throw DataError("'" + file.string() + "': truncated mesh");
  TriMesh m;
  m.vertices.resize(nv);
  for (auto& v : m.vertices) v.x() = get<double>(s, off), v.y() = get<double>(s, off), v.z() = get<double>(s, off);
  m.faces.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    if (get<std::uint8_t>(s, off) != 3) throw DataError("'" + file.string() + "': face " + std::to_string(i) + " is not a triangle");
    auto& f = m.faces[i];
    f.x() = get<int>(s, off), f.y() = get<int>(s, off), f.z() = get<int>(s, off);
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= nv)
        throw DataError("'" + file.string() + "': face " + std::to_string(i) + " names vertex " + std::to_string(f[k]));
  }
  return m;
}

}  // namespace ibrflow::data
