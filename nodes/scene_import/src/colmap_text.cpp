// COLMAP's text form: cameras.txt, images.txt (two lines per image), points3D.txt.
#include "ibrflow/scene_import/colmap.h"

#include "ibrflow/fsutil.h"
#include "util.h"

#include <cmath>
#include <limits>
#include <set>

namespace ibrflow::scene_import {

using namespace detail;

namespace {

void read_cameras(ColmapModel& m, const fs::path& file) {
  TextFile f(file);
  std::set<int> ids;
  std::string_view line;
  while (f.next_data(line)) {
    Tokens t(line, f);
    ColmapCamera c;
    c.line = f.line_no();
    c.id = static_cast<int>(t.integer_in("CAMERA_ID", 0, kMaxId));
    if (!ids.insert(c.id).second) f.fail("duplicate camera id " + std::to_string(c.id));
    c.model = std::string(t.word("MODEL"));
    const CameraModelInfo* info = colmap_camera_model(c.model);
    if (!info) f.fail("unknown camera model '" + c.model + "'");
    const long long w = t.integer("WIDTH"), h = t.integer("HEIGHT");
    if (w <= 0 || h <= 0)
      f.fail("camera " + std::to_string(c.id) + " has an empty size " + std::to_string(w) + "x" + std::to_string(h));
    if (w > kMaxImageSide || h > kMaxImageSide)
      f.fail("camera " + std::to_string(c.id) + " size " + std::to_string(w) + "x" + std::to_string(h) +
             ": WIDTH and HEIGHT must be in " + range_text(1, kMaxImageSide));
    c.width = static_cast<std::uint64_t>(w);
    c.height = static_cast<std::uint64_t>(h);
    while (!t.done()) c.params.push_back(t.real("camera parameter"));
    if (c.params.size() != static_cast<std::size_t>(info->num_params))
      f.fail(c.model + " takes " + std::to_string(info->num_params) + " params, the line has " +
             std::to_string(c.params.size()));
    m.cameras.push_back(std::move(c));
  }
}

void read_images(ColmapModel& m, const fs::path& file) {
  TextFile f(file);
  std::set<int> ids;
  std::string_view line;
  while (f.next_data(line)) {
    Tokens t(line, f);
    ColmapImage im;
    im.line = f.line_no();
    im.id = static_cast<int>(t.integer_in("IMAGE_ID", 0, kMaxId));
    if (!ids.insert(im.id).second) f.fail("duplicate image id " + std::to_string(im.id));
    for (auto& q : im.q) q = t.real("quaternion component");
    for (int k = 0; k < 3; ++k) im.t[k] = t.real("translation component");
    im.camera_id = static_cast<int>(t.integer_in("CAMERA_ID", 0, kMaxId));
    // COLMAP writes the name verbatim, spaces and all, as the last field.
    im.name = std::string(t.rest());
    if (im.name.empty()) f.fail("image " + std::to_string(im.id) + " has no NAME");
    // The POINTS2D line always follows, even when empty (as COLMAP reads it).
    std::string_view pts;
    if (f.next(pts)) {
      Tokens p(pts, f);
      while (!p.done()) {
        ColmapPoint2D q;
        q.x = p.real("POINTS2D x");
        q.y = p.real("POINTS2D y");
        if (p.done())
          p.fail("POINTS2D entry " + std::to_string(im.points2d.size()) +
                 " lacks its POINT3D_ID (expected X Y POINT3D_ID triples)");
        q.point3d_id = p.integer_in("POINT3D_ID", -1, std::numeric_limits<std::int64_t>::max());  // -1: none
        im.points2d.push_back(q);
      }
    }
    m.images.push_back(std::move(im));
  }
}

void read_points(ColmapModel& m, const fs::path& file) {
  TextFile f(file);
  std::set<std::uint64_t> ids;
  std::string_view line;
  while (f.next_data(line)) {
    Tokens t(line, f);
    ColmapPoint3D p;
    p.line = f.line_no();
    const long long id = t.integer_in("POINT3D_ID", 0, std::numeric_limits<std::int64_t>::max());
    p.id = static_cast<std::uint64_t>(id);
    if (!ids.insert(p.id).second) f.fail("duplicate point id " + std::to_string(id));
    for (int k = 0; k < 3; ++k) p.X[k] = t.real("point coordinate");
    for (auto& c : p.rgb) {
      c = static_cast<std::uint8_t>(t.integer_in("colour component", 0, 255));
    }
    p.error = t.real("ERROR");
    while (!t.done()) {
      ColmapTrackElement e;
      e.image_id = static_cast<int>(t.integer_in("TRACK image id", 0, kMaxId));
      if (t.done())
        t.fail("TRACK entry " + std::to_string(p.track.size()) +
               " lacks its POINT2D_IDX (expected IMAGE_ID POINT2D_IDX pairs)");
      e.point2d_idx = static_cast<int>(t.integer_in("TRACK POINT2D_IDX", 0, kMaxId));
      p.track.push_back(e);
    }
    m.points.push_back(std::move(p));
  }
}

}  // namespace

ColmapModel read_colmap_text(const fs::path& dir) {
  ColmapModel m;
  m.set_files(dir, false);
  read_cameras(m, m.cameras_file);
  read_images(m, m.images_file);
  read_points(m, m.points_file);
  return m;
}

void write_colmap_text(const ColmapModel& m, const fs::path& dir) {
  fs::create_directories(dir);
  std::string s =
      "# Camera list with one line of data per camera:\n"
      "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
      "# Number of cameras: " +
      std::to_string(m.cameras.size()) + "\n";
  for (const auto& c : m.cameras) {
    s += std::to_string(c.id) + " " + c.model + " " + std::to_string(c.width) + " " + std::to_string(c.height);
    for (double p : c.params) s += " " + num17(p);
    s += "\n";
  }
  write_file_atomic(dir / "cameras.txt", s, false);

  std::size_t obs = 0;
  for (const auto& im : m.images) obs += im.points2d.size();
  s = "# Image list with two lines of data per image:\n"
      "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
      "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
      "# Number of images: " +
      std::to_string(m.images.size()) + ", mean observations per image: " +
      num17(m.images.empty() ? 0.0 : static_cast<double>(obs) / static_cast<double>(m.images.size())) + "\n";
  for (const auto& im : m.images) {
    s += std::to_string(im.id);
    for (double q : im.q) s += " " + num17(q);
    for (int k = 0; k < 3; ++k) s += " " + num17(im.t[k]);
    s += " " + std::to_string(im.camera_id) + " " + im.name + "\n";
    for (std::size_t i = 0; i < im.points2d.size(); ++i) {
      const auto& p = im.points2d[i];
      s += (i ? " " : "") + num17(p.x) + " " + num17(p.y) + " " + std::to_string(p.point3d_id);
    }
    s += "\n";
  }
  write_file_atomic(dir / "images.txt", s, false);

  std::size_t track = 0;
  for (const auto& p : m.points) track += p.track.size();
  s = "# 3D point list with one line of data per point:\n"
      "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      "# Number of points: " +
      std::to_string(m.points.size()) + ", mean track length: " +
      num17(m.points.empty() ? 0.0 : static_cast<double>(track) / static_cast<double>(m.points.size())) + "\n";
  for (const auto& p : m.points) {
    s += std::to_string(p.id);
    for (int k = 0; k < 3; ++k) s += " " + num17(p.X[k]);
    for (auto c : p.rgb) s += " " + std::to_string(c);
    s += " " + num17(p.error);
    for (const auto& e : p.track) s += " " + std::to_string(e.image_id) + " " + std::to_string(e.point2d_idx);
    s += "\n";
  }
  write_file_atomic(dir / "points3D.txt", s, false);
}

}  // namespace ibrflow::scene_import
