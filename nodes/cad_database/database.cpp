#include "ibrflow/cad_database/database.h"

#include "ibrflow/cad_database/hog.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/npy.h"
#include "ibrflow/data/objects.h"

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace ibrflow::cad_database {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

std::vector<Viewpoint> viewpoints(const ViewGrid& g) {
  if (!(g.azimuth_step_deg > 0) || g.azimuth_step_deg > 360)
    throw std::invalid_argument("azimuth step must be in (0, 360] deg");
  if (g.elevations_deg.empty()) throw std::invalid_argument("at least one elevation is needed");
  const int n = std::max(1, static_cast<int>(std::lround(360.0 / g.azimuth_step_deg)));
  std::vector<Viewpoint> out;
  for (double e : g.elevations_deg) {
    if (!(e > -90 && e < 90)) throw std::invalid_argument("elevations must be in (-90, 90) deg");
    for (int a = 0; a < n; ++a) out.push_back({static_cast<int>(out.size()), a * 360.0 / n, e});
  }
  return out;
}

data::Camera render_camera(const Eigen::Vector3d& dims, const Viewpoint& v, int size, double distance) {
  const double radius = std::max(0.5 * dims.norm(), 1e-6);
  // Never inside the bounding sphere: the whole model stays in front.
  const double d = std::max(distance, 1.05 * radius);
  const double a = v.azimuth_deg * kPi / 180, e = v.elevation_deg * kPi / 180;
  const Eigen::Vector3d target(0, 0, 0.5 * dims.z());
  const Eigen::Vector3d C =
      target + d * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  const Eigen::Vector3d fwd = (target - C).normalized();
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = fwd.cross(right);
  data::Camera c;
  char name[32];
  std::snprintf(name, sizeof name, "a%03.0f_e%02.0f", v.azimuth_deg, v.elevation_deg);
  c.name = name;
  c.width = c.height = size;
  // The sphere's silhouette half-angle asin(r / d) spans 95 % of the half image.
  c.fx = c.fy = 0.95 * 0.5 * size / std::tan(std::asin(std::min(radius / d, 0.999)));
  c.cx = c.cy = 0.5 * size;
  c.R.row(0) = right.transpose();
  c.R.row(1) = down.transpose();
  c.R.row(2) = fwd.transpose();
  c.t = -c.R * C;
  return c;
}

int descriptor_dims() {
  const int cells = kDescriptorPx / kDescriptorCell;
  return cells * cells * kHogDims;
}

std::vector<float> shape_descriptor(const cv::Mat& bgr, const cv::Rect2d& box, const cv::Mat& mask) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw std::invalid_argument("shape descriptor: an 8-bit BGR image is needed");
  const double side = std::max(box.width, box.height);
  if (!(side > 0) || !std::isfinite(side)) return std::vector<float>(static_cast<std::size_t>(descriptor_dims()), 0.0f);
  const double cx = box.x + 0.5 * box.width, cy = box.y + 0.5 * box.height;
  // The square crop by an affine warp: parts outside the image become grey.
  const double s = kDescriptorPx / side;
  cv::Matx23d A(s, 0, 0.5 * kDescriptorPx - s * cx, 0, s, 0.5 * kDescriptorPx - s * cy);
  // Only the object counts: a render's pixels outside its mask, a photo's
  // outside the box, become grey (the square crop of a long car is mostly
  // street otherwise, whose edges would outweigh the car's).
  cv::Mat src(bgr.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  if (!mask.empty()) {
    bgr.copyTo(src, mask);
  } else {
    const cv::Rect r = cv::Rect(cv::Point(static_cast<int>(std::floor(box.x)), static_cast<int>(std::floor(box.y))),
                                cv::Point(static_cast<int>(std::ceil(box.x + box.width)),
                                          static_cast<int>(std::ceil(box.y + box.height)))) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (!r.empty()) bgr(r).copyTo(src(r));
  }
  cv::Mat crop;
  cv::warpAffine(src, crop, A, {kDescriptorPx, kDescriptorPx}, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR,
                 cv::BORDER_CONSTANT, cv::Scalar(128, 128, 128));
  const HogMap m = hog(crop, kDescriptorCell);
  std::vector<float> v = hog_window(m, 0, 0, kDescriptorPx / kDescriptorCell, kDescriptorPx / kDescriptorCell);
  normalise_l2(v);
  return v;
}

std::string mesh_file(int model) {
  char b[32];
  std::snprintf(b, sizeof b, "%03d/mesh.ply", model);
  return b;
}

std::string render_stem(int model, int view) {
  char b[32];
  std::snprintf(b, sizeof b, "%03d/%03d", model, view);
  return b;
}

namespace {
cv::Mat read_listed_image(const Artifact& a, const std::string& rel, int flags) {
  if (!a.has_file(rel)) throw data::DataError("model database '" + a.dir().string() + "': missing file '" + rel + "'");
  cv::Mat m = cv::imread(a.file(rel).string(), flags);
  if (m.empty()) throw data::DataError("model database '" + a.dir().string() + "': cannot read " + rel);
  return m;
}
}  // namespace

cv::Mat Database::colour(int model, int view) const {
  return read_listed_image(artifact, stem(model, view) + ".png", cv::IMREAD_COLOR);
}
cv::Mat Database::mask(int model, int view) const {
  return read_listed_image(artifact, stem(model, view) + ".mask.png", cv::IMREAD_GRAYSCALE);
}
cv::Mat Database::depth(int model, int view) const {
  const std::string rel = stem(model, view) + ".depth.npy";
  if (!artifact.has_file(rel)) throw data::DataError("model database: missing file '" + rel + "'");
  const data::NpyArray n = data::read_npy(artifact.file(rel));
  if (n.dtype != "<f4" || n.shape != std::vector<std::size_t>{std::size_t(size), std::size_t(size)})
    throw data::DataError("model database: " + rel + " is not float32 [" + std::to_string(size) + ", " +
                          std::to_string(size) + "]");
  cv::Mat d(size, size, CV_32F);
  std::memcpy(d.data, n.bytes.data(), d.total() * sizeof(float));
  return d;
}
data::Camera Database::camera(int model, int view) const {
  return render_camera(models.at(static_cast<std::size_t>(model)).dimensions, views.at(static_cast<std::size_t>(view)),
                       size, distance);
}
cv::Rect Database::mask_box(int model, int view) const { return cv::boundingRect(mask(model, view)); }

Database read_database(const Artifact& a, bool descriptors) {
  const std::string where = "model database '" + a.dir().string() + "'";
  if (a.type() != DataType::ModelDatabase) throw data::DataError(where + ": not a model_database artifact");
  if (!a.has_file("database.json")) throw data::DataError(where + ": missing database.json");
  Database db;
  db.artifact = a;
  try {
    const json j = json::parse(std::ifstream(a.file("database.json")));
    if (j.value("ibrflow_cad_database", 0) != 1) throw data::DataError(where + ": no 'ibrflow_cad_database': 1");
    db.size = j.at("size").get<int>();
    db.distance = j.at("distance").get<double>();
    for (const auto& v : j.at("viewpoints"))
      db.views.push_back(
          {v.at("index").get<int>(), v.at("azimuth_deg").get<double>(), v.at("elevation_deg").get<double>()});
    for (const auto& m : j.at("models")) {
      CadModel c;
      c.index = m.at("index").get<int>();
      c.name = m.at("name").get<std::string>();
      c.file = m.value("file", std::string());
      const auto& d = m.at("dimensions");
      c.dimensions = {d.at(0).get<double>(), d.at(1).get<double>(), d.at(2).get<double>()};
      c.file_to_model = data::matrix_from_json(m.at("file_to_model"), where + " model " + c.name);
      c.triangles = m.value("triangles", 0);
      c.textured = m.value("textured", false);
      c.boundary_edges = m.value("boundary_edges", 0L);
      c.non_manifold_edges = m.value("non_manifold_edges", 0L);
      c.focal = m.value("focal", 0.0);
      for (const auto& w : m.value("warnings", json::array())) c.warnings.push_back(w.get<std::string>());
      db.models.push_back(std::move(c));
    }
  } catch (const json::exception& e) {
    throw data::DataError(where + ": malformed database.json: " + e.what());
  }
  if (db.size <= 0 || db.views.empty()) throw data::DataError(where + ": no viewpoints or no render size");
  const std::size_t rows = db.models.size() * db.views.size();
  if (descriptors && rows && a.has_file("descriptors.npy")) {
    const data::NpyArray n = data::read_npy(a.file("descriptors.npy"));
    if (n.dtype != "<f4" || n.shape.size() != 2 || n.shape[0] != rows ||
        n.shape[1] != static_cast<std::size_t>(descriptor_dims()))
      throw data::DataError(where + ": descriptors.npy is not float32 [" + std::to_string(rows) + ", " +
                            std::to_string(descriptor_dims()) + "]");
    db.descriptors = cv::Mat(static_cast<int>(rows), descriptor_dims(), CV_32F);
    std::memcpy(db.descriptors.data, n.bytes.data(), db.descriptors.total() * sizeof(float));
  }
  return db;
}

const data::TriMesh* MeshCache::get(int model) {
  auto it = meshes_.find(model);
  if (it == meshes_.end()) {
    std::unique_ptr<data::TriMesh> m;
    const std::string rel = mesh_file(model);
    if (model >= 0 && db_.artifact.has_file(rel))
      m = std::make_unique<data::TriMesh>(data::read_mesh_ply(db_.artifact.file(rel)));
    it = meshes_.emplace(model, std::move(m)).first;
  }
  return it->second.get();
}

}  // namespace ibrflow::cad_database
