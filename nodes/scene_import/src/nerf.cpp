// NeRF / Instant-NGP transforms.json: read into a raw scene, and written
// from a Scene. The file's world frame is kept; each frame's
// transform_matrix is camera->world in OpenGL's camera convention (looking
// down -Z, +Y up), so camera axes Y and Z flip on the way to ours.
#include "ibrflow/fsutil.h"
#include "ibrflow/json_io.h"
#include "ibrflow/scene_import/export.h"
#include "raw.h"
#include "util.h"

#include <cmath>
#include <optional>

namespace ibrflow::scene_import {

using namespace detail;

namespace {

// Intrinsics fields as Instant-NGP writes them, at the top level and
// optionally per frame (per-frame values win).
struct Intrinsics {
  std::optional<double> fl_x, fl_y, cx, cy, w, h, angle_x, angle_y, k1, k2, k3, k4, p1, p2;
  bool fisheye = false;

  void read(const json& o, const std::string& where) {
    auto number = [&](const char* key, std::optional<double>& v) {
      if (!o.contains(key)) return false;
      if (!o[key].is_number()) throw DataError(where + ": '" + key + "' is not a number");
      v = o[key].get<double>();
      if (!std::isfinite(*v)) throw DataError(where + ": '" + key + "' is not finite");
      return true;
    };
    auto get = [&](const char* key, std::optional<double>& v) {
      if (number(key, v) && std::abs(*v) > kMaxMagnitude)
        throw DataError(where + ": '" + key + "' " + num17(*v) +
                        " is out of range (|value| <= " + num17(kMaxMagnitude) + ")");
    };
    // Sizes become int pixels: out of range they would wrap or round to 0.
    auto size = [&](const char* key, std::optional<double>& v) {
      if (number(key, v) && !(*v >= 0.5 && *v < kMaxImageSide + 0.5))
        throw DataError(where + ": '" + key + "' " + num17(*v) + " is outside " + range_text(1, kMaxImageSide) +
                        " (image " + (key[0] == 'w' ? "width" : "height") + " in pixels)");
    };
    get("fl_x", fl_x), get("fl_y", fl_y), get("cx", cx), get("cy", cy), size("w", w), size("h", h);
    get("camera_angle_x", angle_x), get("camera_angle_y", angle_y);
    get("k1", k1), get("k2", k2), get("k3", k3), get("k4", k4), get("p1", p1), get("p2", p2);
    if (o.contains("is_fisheye")) fisheye = o["is_fisheye"].is_boolean() && o["is_fisheye"].get<bool>();
  }
};

double focal_from_angle(double angle, double size, const std::string& where) {
  if (!(angle > 0) || !(angle < M_PI))
    throw DataError(where + ": field-of-view angle " + std::to_string(angle) + " is not in (0, pi)");
  return 0.5 * size / std::tan(0.5 * angle);
}

Lens lens_of(const Intrinsics& in, cv::Size size, const std::string& where) {
  Lens l;
  l.model = "NERF";
  l.where = where;
  l.width = size.width;
  l.height = size.height;
  if (in.fl_x)
    l.fx = *in.fl_x;
  else if (in.angle_x)
    l.fx = focal_from_angle(*in.angle_x, size.width, where);
  else
    throw DataError(where + ": needs 'fl_x' or 'camera_angle_x'");
  if (in.fl_y)
    l.fy = *in.fl_y;
  else if (in.angle_y)
    l.fy = focal_from_angle(*in.angle_y, size.height, where);
  else
    l.fy = l.fx;
  if (!(l.fx > 0) || !(l.fy > 0)) throw DataError(where + ": non-positive focal length");
  // Instant-NGP's cx, cy are in our convention (pixel centres at +0.5) and
  // default to the image centre.
  l.cx = in.cx.value_or(0.5 * size.width);
  l.cy = in.cy.value_or(0.5 * size.height);
  if (in.fisheye) {
    l.kind = Lens::Kind::Fisheye;
    l.coeffs = {in.k1.value_or(0), in.k2.value_or(0), in.k3.value_or(0), in.k4.value_or(0)};
  } else {
    l.kind = Lens::Kind::Brown;
    l.coeffs = {in.k1.value_or(0), in.k2.value_or(0), in.p1.value_or(0), in.p2.value_or(0)};
    if (in.k3.value_or(0) != 0) l.coeffs.push_back(*in.k3);
  }
  return l;
}

bool same_lens(const Lens& a, const Lens& b) {
  return a.kind == b.kind && a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.coeffs == b.coeffs;
}

fs::path locate_image(const fs::path& json_dir, const std::string& file_path, const ImportOptions& opt) {
  const fs::path p(file_path);
  std::vector<fs::path> roots;
  if (opt.images_dir.empty())
    roots = {json_dir / p};
  else
    roots = {opt.images_dir / p, opt.images_dir / p.filename()};
  std::vector<fs::path> c;
  for (const auto& r : roots) {
    c.push_back(r);
    // The Blender synthetic sets name frames without their extension.
    for (const char* ext : {".png", ".jpg", ".jpeg", ".PNG", ".JPG"}) c.push_back(fs::path(r.string() + ext));
  }
  return first_existing(c);
}

Eigen::Matrix4d matrix_of(const json& m, const std::string& where) {
  if (!m.is_array() || m.size() < 3) throw DataError(where + ": 'transform_matrix' must be 4 rows of 4 numbers");
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (std::size_t r = 0; r < m.size() && r < 4; ++r) {
    if (!m[r].is_array() || m[r].size() != 4)
      throw DataError(where + ": 'transform_matrix' row " + std::to_string(r) + " is not 4 numbers");
    for (std::size_t c = 0; c < 4; ++c) {
      if (!m[r][c].is_number()) throw DataError(where + ": 'transform_matrix' has a non-number");
      M(static_cast<int>(r), static_cast<int>(c)) = m[r][c].get<double>();
    }
  }
  if (!M.allFinite()) throw DataError(where + ": 'transform_matrix' is not finite");
  if (M.cwiseAbs().maxCoeff() > kMaxMagnitude)
    throw DataError(where + ": 'transform_matrix' holds " + num17(M.cwiseAbs().maxCoeff()) +
                    ", out of range (|value| <= " + num17(kMaxMagnitude) + ")");
  return M;
}

const Eigen::Matrix3d kFlipYZ = Eigen::Vector3d(1, -1, -1).asDiagonal();

}  // namespace

namespace detail {

RawScene read_nerf(const fs::path& file, const ImportOptions& opt) {
  json j;
  try {
    // Bounded: regular files only, nesting and size capped, duplicate keys refused.
    j = read_json_file(file);
  } catch (const json::exception& e) {
    throw DataError(printable(file.string()) + ": malformed JSON: " + e.what());
  } catch (const DataError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw DataError(printable(e.what()));
  }
  check_images_dir(opt.images_dir);
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array())
    throw DataError(file.string() + ": no 'frames' array");
  Intrinsics global;
  global.read(j, file.string());
  RawScene raw;
  raw.format = Format::Nerf;
  const fs::path dir = file.parent_path();
  for (std::size_t i = 0; i < j["frames"].size(); ++i) {
    const json& fr = j["frames"][i];
    const std::string where = file.string() + " frame " + std::to_string(i);
    if (!fr.is_object() || !fr.contains("file_path") || !fr["file_path"].is_string())
      throw DataError(where + ": no 'file_path' string");
    if (!fr.contains("transform_matrix")) throw DataError(where + ": no 'transform_matrix'");
    Intrinsics in = global;
    in.read(fr, where);
    RawView v;
    v.name = fr["file_path"].get<std::string>();
    v.where = where;
    v.image = locate_image(dir, v.name, opt);
    cv::Size size;
    if (in.w && in.h)
      size = cv::Size(static_cast<int>(std::lround(*in.w)), static_cast<int>(std::lround(*in.h)));
    else
      size = image_size(v.image, where);
    if (size.width <= 0 || size.height <= 0) throw DataError(where + ": empty image size");
    Lens l = lens_of(in, size, where);
    v.lens = raw.lenses.size();
    for (std::size_t k = 0; k < raw.lenses.size(); ++k)
      if (same_lens(raw.lenses[k], l)) v.lens = k;
    if (v.lens == raw.lenses.size()) raw.lenses.push_back(std::move(l));
    const Eigen::Matrix4d M = matrix_of(fr["transform_matrix"], where);
    const Eigen::Matrix3d c2w = nearest_rotation(M.topLeftCorner<3, 3>() * kFlipYZ, where + " transform_matrix");
    v.R = c2w.transpose();
    v.t = -v.R * M.topRightCorner<3, 1>();
    raw.views.push_back(std::move(v));
  }
  if (raw.views.empty()) throw DataError(file.string() + ": 'frames' is empty");
  return raw;
}

}  // namespace detail

void export_nerf(const data::Scene& scene, const fs::path& file, bool user_frame) {
  const data::Scene s = user_frame ? to_user_frame(scene) : scene;
  json frames = json::array();
  for (const auto& c : s.cameras) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = c.R.transpose() * kFlipYZ;
    M.topRightCorner<3, 1>() = c.centre();
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    frames.push_back({{"file_path", c.name},
                      {"fl_x", c.fx},
                      {"fl_y", c.fy},
                      {"cx", c.cx},
                      {"cy", c.cy},
                      {"w", c.width},
                      {"h", c.height},
                      {"transform_matrix", rows}});
  }
  json j = json::object();
  if (!s.cameras.empty() && s.cameras[0].fx > 0)  // for tools that read only the angle
    j["camera_angle_x"] = 2 * std::atan(0.5 * s.cameras[0].width / s.cameras[0].fx);
  j["frames"] = frames;
  if (file.has_parent_path()) fs::create_directories(file.parent_path());
  write_file_atomic(file, j.dump(2) + "\n", false);
}

}  // namespace ibrflow::scene_import
