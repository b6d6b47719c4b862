// COLMAP's binary form, little endian, laid out as read_write_model.py reads it:
//   cameras.bin   u64 n; n x {i32 id, i32 model, u64 width, u64 height, f64 params[]}
//   images.bin    u64 n; n x {i32 id, f64 q[4], f64 t[3], i32 camera, name '\0',
//                             u64 m, m x {f64 x, f64 y, i64 point3d}}
//   points3D.bin  u64 n; n x {u64 id, f64 xyz[3], u8 rgb[3], f64 error,
//                             u64 m, m x {i32 image, i32 point2d}}
#include "ibrflow/scene_import/colmap.h"

#include "ibrflow/fsutil.h"
#include "util.h"

#include <bit>
#include <cmath>
#include <limits>
#include <set>

static_assert(std::endian::native == std::endian::little, "COLMAP binary I/O assumes a little-endian host");

namespace ibrflow::scene_import {

using namespace detail;

namespace {

void expect_end(const BinaryReader& r) {
  if (r.left() != 0)
    throw DataError(r.file().string() + ": " + std::to_string(r.left()) + " unexpected bytes after the last record");
}

void read_cameras(ColmapModel& m) {
  BinaryReader r(m.cameras_file);
  const auto n = r.count(24, "camera count");
  std::set<int> ids;
  for (std::uint64_t i = 0; i < n; ++i) {
    r.record(i + 1);
    ColmapCamera c;
    c.line = i + 1;
    // COLMAP's ids are uint32; ours are int, so the top half is refused.
    c.id = static_cast<int>(r.get_in<std::uint32_t>("camera id", 0, kMaxId));
    if (!ids.insert(c.id).second) throw DataError(r.context() + ": duplicate camera id " + std::to_string(c.id));
    const int model = r.get<std::int32_t>("model id");
    const CameraModelInfo* info = colmap_camera_model(model);
    if (!info) throw DataError(r.context() + ": unknown camera model id " + std::to_string(model));
    c.model = std::string(info->name);
    c.width = r.get<std::uint64_t>("width");
    c.height = r.get<std::uint64_t>("height");
    if (c.width == 0 || c.height == 0 || c.width > kMaxImageSide || c.height > kMaxImageSide)
      throw DataError(r.context() + ": camera " + std::to_string(c.id) + " has an implausible size " +
                      std::to_string(c.width) + "x" + std::to_string(c.height) + " (width and height must be in " +
                      range_text(1, kMaxImageSide) + ")");
    for (int k = 0; k < info->num_params; ++k) c.params.push_back(r.real("camera parameter"));
    m.cameras.push_back(std::move(c));
  }
  expect_end(r);
}

void read_images(ColmapModel& m) {
  BinaryReader r(m.images_file);
  const auto n = r.count(64 + 1 + 8, "image count");
  std::set<int> ids;
  for (std::uint64_t i = 0; i < n; ++i) {
    r.record(i + 1);
    ColmapImage im;
    im.line = i + 1;
    im.id = static_cast<int>(r.get_in<std::uint32_t>("image id", 0, kMaxId));
    r.record(i + 1, "image " + std::to_string(im.id));
    if (!ids.insert(im.id).second) throw DataError(r.context() + ": duplicate image id");
    for (auto& q : im.q) q = r.real("quaternion component");
    for (int k = 0; k < 3; ++k) im.t[k] = r.real("translation component");
    im.camera_id = static_cast<int>(r.get_in<std::uint32_t>("camera id", 0, kMaxId));
    im.name = r.cstring("name");
    if (im.name.empty()) throw DataError(r.context() + ": empty image name");
    im.points2d.resize(r.count(24, "POINTS2D count"));
    for (auto& p : im.points2d) {
      p.x = r.real("POINTS2D x");
      p.y = r.real("POINTS2D y");
      p.point3d_id = r.get<std::int64_t>("POINT3D_ID");
      if (p.point3d_id < -1) {  // -1: not triangulated; COLMAP's invalid id (2^64-1) reads as -1 too
        r.record(i + 1, "image " + std::to_string(im.id));
        throw DataError(r.context() + ": POINT3D_ID " + std::to_string(p.point3d_id) + " is outside -1.." +
                        std::to_string(std::numeric_limits<std::int64_t>::max()));
      }
    }
    m.images.push_back(std::move(im));
  }
  expect_end(r);
}

void read_points(ColmapModel& m) {
  BinaryReader r(m.points_file);
  const auto n = r.count(43 + 8, "point count");
  std::set<std::uint64_t> ids;
  m.points.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    r.record(i + 1);
    ColmapPoint3D p;
    p.line = i + 1;
    // As int64 everywhere else (POINTS2D hold them signed).
    p.id = r.get_in<std::uint64_t>("point id", 0, std::numeric_limits<std::int64_t>::max());
    if (!ids.insert(p.id).second) {
      r.record(i + 1, "point " + std::to_string(p.id));
      throw DataError(r.context() + ": duplicate point id");
    }
    for (int k = 0; k < 3; ++k) p.X[k] = r.get<double>("coordinate");
    for (auto& c : p.rgb) c = r.get<std::uint8_t>("colour");
    p.error = r.get<double>("error");
    p.track.resize(r.count(8, "track length"));
    for (auto& e : p.track) {
      e.image_id = static_cast<int>(r.get_in<std::uint32_t>("track image id", 0, kMaxId));
      e.point2d_idx = static_cast<int>(r.get_in<std::uint32_t>("track POINT2D_IDX", 0, kMaxId));
    }
    // Checked after the fact so the common case builds no message.
    if (!p.X.allFinite() || !std::isfinite(p.error)) {
      r.record(i + 1, "point " + std::to_string(p.id));
      throw DataError(r.context() + ": " + (p.X.allFinite() ? "error" : "coordinate") + " is not finite");
    }
    if (Eigen::Index k; p.X.cwiseAbs().maxCoeff(&k) > kMaxMagnitude || std::abs(p.error) > kMaxMagnitude) {
      r.record(i + 1, "point " + std::to_string(p.id));
      const bool x = std::abs(p.X[k]) > kMaxMagnitude;
      throw DataError(r.context() + ": " + (x ? "coordinate " + num17(p.X[k]) : "error " + num17(p.error)) +
                      " is out of range (|value| <= " + num17(kMaxMagnitude) + ")");
    }
    m.points.push_back(std::move(p));
  }
  expect_end(r);
}

template <class T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

}  // namespace

ColmapModel read_colmap_binary(const fs::path& dir) {
  ColmapModel m;
  m.set_files(dir, true);
  read_cameras(m);
  read_images(m);
  read_points(m);
  return m;
}

void write_colmap_binary(const ColmapModel& m, const fs::path& dir) {
  fs::create_directories(dir);
  std::string s;
  put<std::uint64_t>(s, m.cameras.size());
  for (const auto& c : m.cameras) {
    const CameraModelInfo* info = colmap_camera_model(c.model);
    if (!info || c.params.size() != static_cast<std::size_t>(info->num_params))
      throw DataError("write_colmap_binary: camera " + std::to_string(c.id) + " has model '" + c.model + "' with " +
                      std::to_string(c.params.size()) + " params");
    put<std::int32_t>(s, c.id);
    put<std::int32_t>(s, info->id);
    put<std::uint64_t>(s, c.width);
    put<std::uint64_t>(s, c.height);
    for (double p : c.params) put(s, p);
  }
  write_file_atomic(dir / "cameras.bin", s, false);

  s.clear();
  put<std::uint64_t>(s, m.images.size());
  for (const auto& im : m.images) {
    put<std::int32_t>(s, im.id);
    for (double q : im.q) put(s, q);
    for (int k = 0; k < 3; ++k) put(s, im.t[k]);
    put<std::int32_t>(s, im.camera_id);
    s += im.name;
    s.push_back('\0');
    put<std::uint64_t>(s, im.points2d.size());
    for (const auto& p : im.points2d) put(s, p.x), put(s, p.y), put(s, p.point3d_id);
  }
  write_file_atomic(dir / "images.bin", s, false);

  s.clear();
  put<std::uint64_t>(s, m.points.size());
  for (const auto& p : m.points) {
    put(s, p.id);
    for (int k = 0; k < 3; ++k) put(s, p.X[k]);
    for (auto c : p.rgb) put(s, c);
    put(s, p.error);
    put<std::uint64_t>(s, p.track.size());
    for (const auto& e : p.track) put<std::int32_t>(s, e.image_id), put<std::int32_t>(s, e.point2d_idx);
  }
  write_file_atomic(dir / "points3D.bin", s, false);
}

}  // namespace ibrflow::scene_import
