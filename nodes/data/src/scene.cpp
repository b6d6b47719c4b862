#include "ibrflow/data/scene.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/npy.h"
#include "ibrflow/data/stats.h"
#include "ibrflow/fsutil.h"
#include "ply.h"

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ibrflow::data {

bool Camera::project(const Eigen::Vector3d& X, Eigen::Vector2d& px, double* depth) const {
  const Eigen::Vector3d xc = to_camera(X);
  if (depth) *depth = xc.z();
  if (!(xc.z() > 1e-12)) return false;
  px = project_camera(xc);
  return std::isfinite(px.x()) && std::isfinite(px.y());
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d Camera::ray(double x, double y) const {
  const Eigen::Vector3d d((x - cx) / fx, (y - cy) / fy, 1.0);
  return (R.transpose() * d).normalized();
}

Similarity Similarity::then(const Similarity& n) const {
  Similarity r;
  r.scale = n.scale * scale;
  r.R = n.R * R;
  r.t = n.scale * (n.R * t) + n.t;
  return r;
}

void transform_scene(Scene& s, const Similarity& sim) {
  // x' = s R0 x + t0, and camera space scales with the scene so projections
  // are unchanged: R' = R R0^T, t' = s t - R' t0.
  for (auto& c : s.cameras) {
    const Eigen::Matrix3d Rn = c.R * sim.R.transpose();
    c.t = sim.scale * c.t - Rn * sim.t;
    c.R = Rn;
  }
  for (auto& p : s.points) p.X = sim.apply(p.X);
  if (s.mesh)
    for (auto& v : s.mesh->vertices) v = sim.apply(v);
  s.to_internal = s.to_internal.then(sim);
}

Similarity normalise_scene(Scene& s) {
  if (s.cameras.empty()) throw DataError("scene has no cameras");
  Eigen::Vector3d centre;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v;
    for (const auto& c : s.cameras) v.push_back(c.centre()[k]);
    centre[k] = upper_median(v);
  }
  std::vector<double> dist;
  if (!s.points.empty()) {
    // Distance of each point to the cameras that see it (or to all cameras
    // when a point has no track), which is what depth precision depends on.
    for (const auto& p : s.points) {
      if (p.track.empty()) {
        dist.push_back((p.X - centre).norm());
        continue;
      }
      for (const auto& o : p.track)
        if (o.view >= 0 && o.view < static_cast<int>(s.cameras.size()))
          dist.push_back((p.X - s.cameras[static_cast<std::size_t>(o.view)].centre()).norm());
    }
  } else {
    for (const auto& c : s.cameras) dist.push_back((c.centre() - centre).norm());
  }
  const double d = upper_median(dist);
  if (!(d > 1e-12) || !std::isfinite(d))
    throw DataError("scene extent is degenerate (median camera-to-point distance " + std::to_string(d) +
                    "); cannot normalise");
  Similarity sim;
  sim.scale = 1.0 / d;
  sim.t = -sim.scale * centre;
  transform_scene(s, sim);
  return sim;
}

void check_scene(const Scene& s, const std::string& where) {
  auto finite = [](const auto& m) { return m.allFinite(); };
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const auto& c = s.cameras[i];
    const std::string cam = where + ": camera " + std::to_string(i) + " ('" + c.name + "')";
    if (!finite(c.R) || !finite(c.t) || !std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) ||
        !std::isfinite(c.cy))
      throw DataError(cam + " has a non-finite value");
    if (c.width <= 0 || c.height <= 0) throw DataError(cam + " has an empty image size");
    if (!(c.fx > 0) || !(c.fy > 0)) throw DataError(cam + " has a non-positive focal length");
    if (!(c.R.transpose() * c.R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || c.R.determinant() < 0)
      throw DataError(cam + " has a rotation that is not orthonormal");
  }
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const auto& p = s.points[i];
    if (!finite(p.X)) throw DataError(where + ": point " + std::to_string(i) + " is not finite");
    for (const auto& o : p.track) {
      if (o.view < 0 || o.view >= static_cast<int>(s.cameras.size()))
        throw DataError(where + ": point " + std::to_string(i) + " refers to unknown view " + std::to_string(o.view));
      if (!finite(o.xy)) throw DataError(where + ": point " + std::to_string(i) + " has a non-finite observation");
    }
  }
}

json SceneSummary::to_json() const {
  return {{"views", views},
          {"points", points},
          {"observations", observations},
          {"width", width},
          {"height", height},
          {"mean_track_length", mean_track_length},
          {"mean_reprojection_error_px", mean_reprojection_error_px},
          {"points_per_view", points_per_view}};
}

SceneSummary summarize(const Scene& s) {
  SceneSummary r;
  r.views = static_cast<int>(s.cameras.size());
  r.points = s.points.size();
  r.points_per_view.assign(s.cameras.size(), 0);
  if (!s.cameras.empty()) r.width = s.cameras[0].width, r.height = s.cameras[0].height;
  double err = 0;
  std::size_t n_err = 0;
  for (const auto& p : s.points) {
    r.observations += p.track.size();
    for (const auto& o : p.track) {
      if (o.view < 0 || o.view >= r.views) continue;
      ++r.points_per_view[static_cast<std::size_t>(o.view)];
      Eigen::Vector2d px;
      if (s.cameras[static_cast<std::size_t>(o.view)].project(p.X, px)) {
        err += (px - o.xy).norm();
        ++n_err;
      }
    }
  }
  r.mean_track_length = r.points ? static_cast<double>(r.observations) / static_cast<double>(r.points) : 0;
  r.mean_reprojection_error_px = n_err ? err / static_cast<double>(n_err) : 0;
  return r;
}

namespace {

json mat_json(const Eigen::Matrix3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}
json vec_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

Eigen::Matrix3d mat_of(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 9) throw DataError(where + ": expected 9 numbers");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[static_cast<std::size_t>(3 * r + c)].get<double>();
  return m;
}
Eigen::Vector3d vec_of(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw DataError(where + ": expected 3 numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

std::string image_file(std::size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "images/%04zu.png", i);
  return b;
}

}  // namespace

json camera_to_json(const Camera& c) {
  return {{"name", c.name}, {"image", c.image}, {"width", c.width}, {"height", c.height}, {"fx", c.fx},
          {"fy", c.fy},     {"cx", c.cx},       {"cy", c.cy},       {"R", mat_json(c.R)}, {"t", vec_json(c.t)}};
}

Camera camera_from_json(const json& c, const std::string& where) {
  Camera cam;
  cam.name = c.at("name").get<std::string>();
  cam.image = c.at("image").get<std::string>();
  cam.width = c.at("width").get<int>();
  cam.height = c.at("height").get<int>();
  cam.fx = c.at("fx").get<double>();
  cam.fy = c.at("fy").get<double>();
  cam.cx = c.at("cx").get<double>();
  cam.cy = c.at("cy").get<double>();
  cam.R = mat_of(c.at("R"), where + " camera '" + cam.name + "' R");
  cam.t = vec_of(c.at("t"), where + " camera '" + cam.name + "' t");
  return cam;
}

void write_scene_image(ArtifactWriter& out, std::size_t i, const Camera& c, const cv::Mat& image) {
  if (image.cols != c.width || image.rows != c.height)
    throw DataError("write_scene: image " + std::to_string(i) + " ('" + c.name + "') is " + std::to_string(image.cols) +
                    "x" + std::to_string(image.rows) + ", its camera says " + std::to_string(c.width) + "x" +
                    std::to_string(c.height));
  const std::string file = image_file(i);
  if (!cv::imwrite(out.path(file).string(), image)) throw DataError("write_scene: cannot write " + file);
}

void write_scene(ArtifactWriter& out, Scene s, const std::vector<cv::Mat>& images) {
  if (images.size() != s.cameras.size())
    throw DataError("write_scene: " + std::to_string(images.size()) + " images for " +
                    std::to_string(s.cameras.size()) + " cameras");
  check_scene(s, "scene being written");
  for (std::size_t i = 0; i < s.cameras.size(); ++i) write_scene_image(out, i, s.cameras[i], images[i]);
  write_scene_files(out, std::move(s));
}

void write_scene_files(ArtifactWriter& out, Scene s) {
  check_scene(s, "scene being written");
  json cams = json::array();
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    auto& c = s.cameras[i];
    c.image = image_file(i);
    if (!std::filesystem::is_regular_file(out.path(c.image)))
      throw DataError("write_scene: no image " + c.image + " of camera '" + c.name + "' was written");
    cams.push_back(camera_to_json(c));
  }
  std::vector<double> tracks;
  std::size_t m = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (const auto& o : s.points[i].track) {
      tracks.insert(tracks.end(), {static_cast<double>(i), static_cast<double>(o.view), o.xy.x(), o.xy.y()});
      ++m;
    }
  write_points_ply(out.path("points.ply"), s.points);
  write_npy<double>(out.path("tracks.npy"), {m, 4}, tracks.data());
  if (s.mesh) write_mesh_ply(out.path("mesh.ply"), *s.mesh);
  const json j = {
      {"ibrflow_scene", 1},
      {"format", s.format},
      {"source", s.source},
      {"to_internal",
       {{"scale", s.to_internal.scale}, {"R", mat_json(s.to_internal.R)}, {"t", vec_json(s.to_internal.t)}}},
      {"cameras", cams},
      {"points", s.points.size()},
      {"observations", m},
      {"mesh", s.mesh.has_value()},
      {"extra", s.extra}};
  out.write_json("scene.json", j);
  out.meta()["summary"] = summarize(s).to_json();
  out.meta()["format"] = s.format;
}

Scene read_scene(const Artifact& a, const SceneParts& parts) {
  const std::string where = "scene '" + a.dir().string() + "'";
  Scene s;
  try {
    const json j = json::parse(read_file(a.file("scene.json")));
    if (j.value("ibrflow_scene", 0) != 1) throw DataError(where + ": scene.json has no 'ibrflow_scene': 1");
    s.format = j.value("format", "");
    s.source = j.value("source", "");
    const auto& ti = j.at("to_internal");
    s.to_internal.scale = ti.at("scale").get<double>();
    s.to_internal.R = mat_of(ti.at("R"), where + " to_internal.R");
    s.to_internal.t = vec_of(ti.at("t"), where + " to_internal.t");
    for (const auto& c : j.at("cameras")) s.cameras.push_back(camera_from_json(c, where));
    s.extra = j.value("extra", json::object());
    if (!parts.points) {
      check_scene(s, where);
      return s;
    }
    s.points = read_points_ply(a.file("points.ply"));
    // Scanned in blocks: a chunk keeps a few of its own views' rows out of
    // 12.5 M at 1,000 views, and never holds the 400 MB table.
    NpyReader tr(a.file("tracks.npy"));
    if (tr.dtype() != "<f8" || (tr.count() > 0 && (tr.shape().size() != 2 || tr.shape()[1] != 4)))
      throw DataError(where + ": tracks.npy must be float64 [M, 4]");
    const std::size_t rows = tr.count() / 4;
    const double views = static_cast<double>(s.cameras.size());
    constexpr std::size_t kBlock = 1 << 15;  // rows: 1 MB
    std::vector<double> block(4 * std::min(rows, kBlock));
    for (std::size_t r = 0; r < rows; ++r) {
      if (r % kBlock == 0) tr.read_rows(r, std::min(kBlock, rows - r), block.data());
      const double* d = block.data() + 4 * (r % kBlock);
      const auto pi = static_cast<std::size_t>(d[0]);
      if (pi >= s.points.size())
        throw DataError(where + ": tracks.npy row " + std::to_string(r) + " names point " + std::to_string(pi));
      // Checked here for the rows a view range drops, which check_scene
      // never sees.
      const double v = d[1];
      if (!(v >= 0 && v < views))
        throw DataError(where + ": tracks.npy row " + std::to_string(r) + " names view " + fmt::format("{}", v) +
                        " of " + std::to_string(s.cameras.size()));
      const int view = static_cast<int>(v);
      if (view < parts.first_view || view >= parts.end_view) continue;
      s.points[pi].track.push_back({view, {d[2], d[3]}});
    }
    if (parts.mesh && j.value("mesh", false)) s.mesh = read_mesh_ply(a.file("mesh.ply"));
  } catch (const json::exception& e) {
    throw DataError(where + ": malformed scene.json: " + e.what());
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const DataError*>(&e)) throw;
    throw DataError(where + ": " + e.what());
  }
  check_scene(s, where);
  return s;
}

cv::Mat read_scene_image(const Artifact& a, const Camera& cam) {
  const std::filesystem::path file = a.file(cam.image);
  // imread would block on a FIFO and read a device without end, and says
  // only "cannot read" when the name is a folder.
  if (const std::string p = regular_file_problem(file); !p.empty())
    throw DataError("scene '" + a.dir().string() + "': cannot read " + printable(cam.image) + ": it " + p);
  cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (m.empty()) throw DataError("scene '" + a.dir().string() + "': cannot read " + cam.image);
  if (m.cols != cam.width || m.rows != cam.height)
    throw DataError("scene '" + a.dir().string() + "': " + cam.image + " is " + std::to_string(m.cols) + "x" +
                    std::to_string(m.rows) + ", camera '" + cam.name + "' says " + std::to_string(cam.width) + "x" +
                    std::to_string(cam.height));
  return m;
}

}  // namespace ibrflow::data
