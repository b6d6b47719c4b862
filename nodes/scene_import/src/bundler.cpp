// Bundler v0.3: bundle.out + list.txt, read, written, and turned into a raw
// scene in our conventions.
#include "ibrflow/scene_import/bundler.h"

#include "ibrflow/fsutil.h"
#include "raw.h"
#include "util.h"

#include <limits>
#include <map>

namespace ibrflow::scene_import {

using namespace detail;

namespace {

Eigen::Vector3d row3(TextFile& f, const char* what) {
  std::string_view line;
  if (!f.next_data(line)) f.fail(std::string("file ends where ") + what + " was expected");
  Tokens t(line, f);
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = t.real(what);
  if (!t.done()) t.fail(std::string("more than 3 numbers in ") + what);
  return v;
}

fs::path find_list(const fs::path& bundle_out) {
  const fs::path dir = bundle_out.parent_path();
  std::error_code ec;
  // One that exists but is no regular file (a FIFO, a folder) is taken, so
  // that reading it says what it is.
  for (const fs::path& p : {dir / "list.txt", dir.parent_path() / "list.txt"})
    if (fs::exists(p, ec)) return p;
  throw DataError("no list.txt beside '" + bundle_out.string() + "' or in its parent folder");
}

void read_list(BundlerModel& m) {
  TextFile f(m.list_file);
  std::string_view line;
  while (f.next(line)) {
    if (trim(line).empty()) continue;
    Tokens t(line, f);
    m.images.emplace_back(t.word("image path"));  // then optionally "0 <focal>", unused
  }
  if (m.images.size() != m.cameras.size())
    throw DataError(m.list_file.string() + " lists " + std::to_string(m.images.size()) + " images, " +
                    m.bundle_file.string() + " has " + std::to_string(m.cameras.size()) + " cameras");
}

}  // namespace

BundlerModel read_bundler(const fs::path& bundle_out, const fs::path& list_txt) {
  BundlerModel m;
  m.bundle_file = bundle_out;
  TextFile f(bundle_out);
  std::string_view line;
  if (!f.next(line)) f.fail("empty file");
  if (trim(line).rfind('#', 0) == 0) {
    const auto v = trim(line).find("Bundle file v");
    if (v != std::string_view::npos && trim(line).substr(v + 13) != "0.3")
      f.fail("unsupported Bundler version '" + std::string(trim(line).substr(v + 13)) + "' (only v0.3 is read)");
    if (!f.next_data(line)) f.fail("file ends before the camera and point counts");
  }
  Tokens counts(line, f);
  const long long nc = counts.integer_in("number of cameras", 0, kMaxId);
  const long long np = counts.integer_in("number of points", 0, std::numeric_limits<long long>::max());
  for (long long i = 0; i < nc; ++i) {
    if (!f.next_data(line)) f.fail("file ends in camera " + std::to_string(i) + " of " + std::to_string(nc));
    BundlerCamera c;
    c.line = f.line_no();
    Tokens t(line, f);
    c.f = t.real("focal length");
    c.k1 = t.real("k1");
    c.k2 = t.real("k2");
    if (c.f < 0) t.fail("camera " + std::to_string(i) + " has a negative focal length");
    for (int r = 0; r < 3; ++r) c.R.row(r) = row3(f, "rotation row").transpose();
    c.t = row3(f, "translation");
    m.cameras.push_back(c);
  }
  for (long long i = 0; i < np; ++i) {
    BundlerPoint p;
    p.X = row3(f, "point position");
    p.line = f.line_no();
    const Eigen::Vector3d rgb = row3(f, "point colour");
    for (int k = 0; k < 3; ++k) {
      if (rgb[k] < 0 || rgb[k] > 255) f.fail("colour component outside 0..255");
      p.rgb[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(rgb[k]);
    }
    if (!f.next_data(line)) f.fail("file ends before the view list of point " + std::to_string(i));
    Tokens t(line, f);
    const long long n = t.integer_in("view list length", 0, kMaxId);
    for (long long k = 0; k < n; ++k) {
      BundlerView v;
      const long long cam = t.integer("view camera index");
      if (cam < 0 || cam >= nc)
        t.fail("point " + std::to_string(i) + " refers to unknown camera " + std::to_string(cam) + " (there are " +
               std::to_string(nc) + ")");
      v.camera = static_cast<int>(cam);
      v.key = static_cast<int>(t.integer_in("view key", std::numeric_limits<int>::min(), kMaxId));
      v.x = t.real("view x");
      v.y = t.real("view y");
      p.views.push_back(v);
    }
    if (!t.done()) t.fail("more views than the list length " + std::to_string(n));
    m.points.push_back(std::move(p));
  }
  if (f.next_data(line)) f.fail("unexpected data after the last of " + std::to_string(np) + " points");
  m.list_file = list_txt.empty() ? find_list(bundle_out) : list_txt;
  read_list(m);
  return m;
}

void write_bundler(const BundlerModel& m, const fs::path& dir) {
  fs::create_directories(dir);
  auto v3 = [](const Eigen::Vector3d& v) { return num17(v.x()) + " " + num17(v.y()) + " " + num17(v.z()) + "\n"; };
  std::string s =
      "# Bundle file v0.3\n" + std::to_string(m.cameras.size()) + " " + std::to_string(m.points.size()) + "\n";
  for (const auto& c : m.cameras) {
    s += num17(c.f) + " " + num17(c.k1) + " " + num17(c.k2) + "\n";
    for (int r = 0; r < 3; ++r) s += v3(c.R.row(r).transpose());
    s += v3(c.t);
  }
  for (const auto& p : m.points) {
    s += v3(p.X);
    s += std::to_string(p.rgb[0]) + " " + std::to_string(p.rgb[1]) + " " + std::to_string(p.rgb[2]) + "\n";
    s += std::to_string(p.views.size());
    for (const auto& v : p.views)
      s += " " + std::to_string(v.camera) + " " + std::to_string(v.key) + " " + num17(v.x) + " " + num17(v.y);
    s += "\n";
  }
  write_file_atomic(dir / "bundle.out", s, false);
  std::string list;
  for (const auto& n : m.images) list += n + "\n";
  write_file_atomic(dir / "list.txt", list, false);
}

namespace detail {

RawScene read_bundler_scene(const fs::path& bundle_out, const ImportOptions& opt) {
  const BundlerModel m = read_bundler(bundle_out);
  check_images_dir(opt.images_dir);
  RawScene raw;
  raw.format = Format::Bundler;
  const fs::path base = m.list_file.parent_path();
  // Bundler looks down -Z with +Y up; ours looks down +Z with +Y down.
  const Eigen::Matrix3d D = Eigen::Vector3d(1, -1, -1).asDiagonal();
  std::map<int, std::size_t> view_of_camera;
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < m.cameras.size(); ++i) {
    const BundlerCamera& c = m.cameras[i];
    if (c.f == 0) {  // Bundler's mark of a camera it did not reconstruct
      ++skipped;
      continue;
    }
    const std::string where = m.bundle_file.string() + " line " + std::to_string(c.line);
    const std::string list_where = m.list_file.string() + " entry " + std::to_string(i + 1);
    RawView v;
    v.name = m.images[i];
    v.where = list_where;
    v.image = opt.images_dir.empty()
                  ? base / m.images[i]
                  : first_existing({opt.images_dir / m.images[i], opt.images_dir / fs::path(m.images[i]).filename()});
    // Bundler keeps no image size; centre-relative pixels need it.
    const cv::Size size = image_size(v.image, list_where);
    Lens l;
    l.model = "BUNDLER";
    l.where = where;
    l.width = size.width;
    l.height = size.height;
    l.fx = l.fy = c.f;
    // Bundler's origin is the image centre, which is (w/2, h/2) with pixel
    // centres at integer + 0.5 (as COLMAP's Bundler export assumes).
    l.cx = 0.5 * size.width;
    l.cy = 0.5 * size.height;
    l.kind = Lens::Kind::Brown;
    l.coeffs = {c.k1, c.k2, 0, 0};
    v.lens = raw.lenses.size();
    raw.lenses.push_back(std::move(l));
    v.R = nearest_rotation(D * c.R, where);
    v.t = D * c.t;
    view_of_camera[static_cast<int>(i)] = raw.views.size();
    raw.views.push_back(std::move(v));
  }
  std::size_t dropped = 0;
  for (const auto& p : m.points) {
    data::ScenePoint sp;
    sp.X = p.X;
    sp.rgb = p.rgb;
    for (const auto& o : p.views) {
      auto it = view_of_camera.find(o.camera);
      if (it == view_of_camera.end()) {
        ++dropped;
        continue;
      }
      const Lens& l = raw.lenses[raw.views[it->second].lens];
      sp.track.push_back({static_cast<int>(it->second), {l.cx + o.x, l.cy - o.y}});
    }
    raw.points.push_back(std::move(sp));
  }
  if (skipped)
    raw.warnings.push_back(std::to_string(skipped) + " cameras in " + m.bundle_file.string() +
                           " have f = 0 (not reconstructed) and were left out, with " + std::to_string(dropped) +
                           " observations");
  return raw;
}

}  // namespace detail

}  // namespace ibrflow::scene_import
