// A COLMAP model (either form) becomes a raw scene: lenses from camera
// models, views sorted by name, points sorted by id with their tracks
// resolved to pixels, plus dense outputs found beside the model.
#include "ibrflow/fsutil.h"
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/mesh_io.h"
#include "raw.h"
#include "util.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <map>
#include <numeric>

namespace ibrflow::scene_import {

using namespace detail;

namespace {

constexpr std::array<CameraModelInfo, 12> kModels{{
    {0, "SIMPLE_PINHOLE", 3},
    {1, "PINHOLE", 4},
    {2, "SIMPLE_RADIAL", 4},
    {3, "RADIAL", 5},
    {4, "OPENCV", 8},
    {5, "OPENCV_FISHEYE", 8},
    {6, "FULL_OPENCV", 12},
    {7, "FOV", 5},
    {8, "SIMPLE_RADIAL_FISHEYE", 4},
    {9, "RADIAL_FISHEYE", 5},
    {10, "THIN_PRISM_FISHEYE", 12},
    {11, "RAD_TAN_THIN_PRISM_FISHEYE", 16},
}};

constexpr const char* kSupported =
    "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV, OPENCV_FISHEYE";

Lens lens_of(const ColmapCamera& c, const ColmapModel& m) {
  Lens l;
  l.model = c.model;
  l.where = m.where(m.cameras_file, c.line);
  l.width = static_cast<int>(c.width);
  l.height = static_cast<int>(c.height);
  const auto& p = c.params;
  auto simple = [&](std::size_t n_coeffs) {  // f cx cy k...
    l.fx = l.fy = p[0], l.cx = p[1], l.cy = p[2];
    l.coeffs.assign(4, 0.0);
    for (std::size_t i = 0; i < n_coeffs; ++i) l.coeffs[i] = p[3 + i];
  };
  auto full = [&] {  // fx fy cx cy coeffs...
    l.fx = p[0], l.fy = p[1], l.cx = p[2], l.cy = p[3];
    l.coeffs.assign(p.begin() + 4, p.end());
  };
  if (c.model == "SIMPLE_PINHOLE") {
    simple(0);
    l.kind = Lens::Kind::Pinhole;
  } else if (c.model == "PINHOLE") {
    full();
    l.kind = Lens::Kind::Pinhole;
  } else if (c.model == "SIMPLE_RADIAL" || c.model == "RADIAL") {
    simple(c.model == "RADIAL" ? 2 : 1);
    l.kind = Lens::Kind::Brown;
  } else if (c.model == "OPENCV" || c.model == "FULL_OPENCV") {
    full();  // COLMAP's order is OpenCV's: k1 k2 p1 p2 [k3 k4 k5 k6]
    l.kind = Lens::Kind::Brown;
  } else if (c.model == "OPENCV_FISHEYE") {
    full();
    l.kind = Lens::Kind::Fisheye;
  } else {
    throw DataError("unsupported camera model " + c.model + " in " + l.where + " (supported: " + kSupported + ")");
  }
  if (!(l.fx > 0) || !(l.fy > 0))
    throw DataError(l.where + ": camera " + std::to_string(c.id) + " has a non-positive focal length");
  return l;
}

// Where dense outputs of this model may be: COLMAP's project layout
// (sparse/0 beside dense/0) and its undistorted workspace (sparse/ beside fused.ply).
std::vector<fs::path> dense_dirs(const fs::path& model) {
  fs::path root = model;
  if (model.has_parent_path() && model.parent_path().filename() == "sparse")
    root = model.parent_path().parent_path();
  else if (model.filename() == "sparse")
    root = model.parent_path();
  return {root, root / "dense", root / "dense" / "0"};
}

void add_dense(RawScene& raw, const fs::path& model) {
  std::error_code ec;
  for (const auto& d : dense_dirs(model)) {
    const fs::path fused = d / "fused.ply";
    fs::path mesh;
    // exists(), not is_regular_file(): a FIFO or folder of that name is
    // reported by the reader rather than silently left out.
    for (const char* n : {"meshed-poisson.ply", "meshed-delaunay.ply"})
      if (fs::exists(d / n, ec)) {
        mesh = d / n;
        break;
      }
    const bool has_fused = fs::exists(fused, ec);
    if (!has_fused && mesh.empty()) continue;
    json dense = json::object();
    if (has_fused) {
      auto pts = read_point_cloud(fused);
      dense["fused"] = fused.filename().string();
      dense["fused_points"] = pts.size();
      raw.extra["sparse_points"] = raw.points.size();
      for (auto& p : pts) raw.points.push_back(std::move(p));
    }
    if (!mesh.empty()) {
      raw.mesh = read_mesh(mesh);
      dense["mesh"] = mesh.filename().string();
    }
    dense["folder"] = fs::relative(d, model, ec).generic_string();
    raw.extra["dense"] = dense;
    return;
  }
}

fs::path images_dir(const fs::path& model, const ColmapModel& m, const ImportOptions& opt) {
  if (!opt.images_dir.empty()) return opt.images_dir;
  std::error_code ec;
  const std::vector<fs::path> c{model / "images", model.parent_path() / "images",
                                model.parent_path().parent_path() / "images"};
  for (const auto& d : c)
    if (fs::is_directory(d, ec)) return d;
  // Said here, by folder: per image it would name a file in a folder that
  // was only one guess of three (sparse/images/... for a sparse/0 model).
  std::string looked;
  for (std::size_t i = 0; i < c.size(); ++i)
    looked += (i == 0 ? "'" : i + 1 == c.size() ? " and '" : ", '") + printable(c[i].lexically_normal().string()) + "'";
  throw DataError(printable(m.images_file.string()) + ": no images folder for its " + std::to_string(m.images.size()) +
                  " images: looked for " + looked + " (give the folder with the images option)");
}

}  // namespace

const CameraModelInfo* colmap_camera_model(std::string_view name) {
  for (const auto& m : kModels)
    if (m.name == name) return &m;
  return nullptr;
}

const CameraModelInfo* colmap_camera_model(int id) {
  for (const auto& m : kModels)
    if (m.id == id) return &m;
  return nullptr;
}

std::string ColmapModel::where(const fs::path& file, std::size_t line) const {
  return file.string() + (binary ? " record " : " line ") + std::to_string(line);
}

void ColmapModel::set_files(const fs::path& dir, bool binary_form) {
  binary = binary_form;
  const char* ext = binary ? ".bin" : ".txt";
  cameras_file = dir / (std::string("cameras") + ext);
  images_file = dir / (std::string("images") + ext);
  points_file = dir / (std::string("points3D") + ext);
}

namespace detail {

RawScene read_colmap(const fs::path& model_path, bool binary, const ImportOptions& opt) {
  // "sparse/0/" names the same folder as "sparse/0"; its parent must not be "sparse/0".
  const fs::path model = model_path.filename().empty() ? model_path.parent_path() : model_path;
  const ColmapModel m = binary ? read_colmap_binary(model) : read_colmap_text(model);
  RawScene raw;
  raw.format = binary ? Format::ColmapBinary : Format::ColmapText;
  std::map<int, std::size_t> lens_of_camera;
  for (const auto& c : m.cameras) {
    lens_of_camera[c.id] = raw.lenses.size();
    raw.lenses.push_back(lens_of(c, m));
  }
  // Name order is the photo order users expect, and it does not depend on
  // how COLMAP happened to number or store the images.
  std::vector<std::size_t> order(m.images.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(m.images[a].name, m.images[a].id) < std::tie(m.images[b].name, m.images[b].id);
  });
  check_images_dir(opt.images_dir);
  const fs::path dir = m.images.empty() ? fs::path() : images_dir(model, m, opt);
  std::map<int, std::size_t> view_of_image;
  for (std::size_t i : order) {
    const ColmapImage& im = m.images[i];
    RawView v;
    v.name = im.name;
    v.where = m.where(m.images_file, im.line);
    auto cam = lens_of_camera.find(im.camera_id);
    if (cam == lens_of_camera.end())
      throw DataError(v.where + ": image " + std::to_string(im.id) + " ('" + im.name + "') refers to unknown camera " +
                      std::to_string(im.camera_id));
    v.lens = cam->second;
    const Eigen::Quaterniond q(im.q[0], im.q[1], im.q[2], im.q[3]);
    if (!(q.norm() > 1e-12)) throw DataError(v.where + ": image " + std::to_string(im.id) + " has a zero quaternion");
    v.R = q.normalized().toRotationMatrix();
    v.t = im.t;
    v.image = dir / im.name;
    view_of_image[im.id] = raw.views.size();
    raw.views.push_back(std::move(v));
  }
  std::vector<std::size_t> porder(m.points.size());
  std::iota(porder.begin(), porder.end(), 0);
  std::sort(porder.begin(), porder.end(),
            [&](std::size_t a, std::size_t b) { return m.points[a].id < m.points[b].id; });
  std::size_t mismatched = 0;
  raw.points.reserve(m.points.size());
  for (std::size_t i : porder) {
    const ColmapPoint3D& p = m.points[i];
    data::ScenePoint sp;
    sp.X = p.X;
    sp.rgb = p.rgb;
    sp.error = p.error;
    sp.track.reserve(p.track.size());
    for (const auto& e : p.track) {
      auto v = view_of_image.find(e.image_id);
      if (v == view_of_image.end())
        throw DataError(m.where(m.points_file, p.line) + ": point " + std::to_string(p.id) +
                        " track refers to unknown image " + std::to_string(e.image_id));
      const auto& pts2 = m.images[order[v->second]].points2d;
      if (e.point2d_idx < 0 || static_cast<std::size_t>(e.point2d_idx) >= pts2.size())
        throw DataError(m.where(m.points_file, p.line) + ": point " + std::to_string(p.id) +
                        " track refers to POINT2D_IDX " + std::to_string(e.point2d_idx) + " of image " +
                        std::to_string(e.image_id) + ", which has " + std::to_string(pts2.size()) + " POINTS2D");
      const ColmapPoint2D& o = pts2[static_cast<std::size_t>(e.point2d_idx)];
      if (o.point3d_id != static_cast<std::int64_t>(p.id)) ++mismatched;
      sp.track.push_back({static_cast<int>(v->second), {o.x, o.y}});
    }
    raw.points.push_back(std::move(sp));
  }
  if (mismatched)
    raw.warnings.push_back(std::to_string(mismatched) + " track entries in " + m.points_file.string() +
                           " point at POINTS2D whose POINT3D_ID names another point");
  add_dense(raw, model);
  return raw;
}

}  // namespace detail

}  // namespace ibrflow::scene_import
