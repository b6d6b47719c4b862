#include "ibrflow/render_mixed/mixed.h"

#include "ibrflow/pose_align/raster.h"

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include <stdexcept>

namespace ibrflow::render_mixed {

namespace {

bool finite(const Eigen::Matrix4d& m) { return m.allFinite() && std::abs(m.block<3, 3>(0, 0).determinant()) > 1e-12; }

Eigen::Matrix4d initial_pose(const data::ObjectPose& p) {
  if (p.extra.contains("align") && p.extra["align"].contains("initial_model_to_world"))
    return data::matrix_from_json(p.extra["align"]["initial_model_to_world"],
                                  "object " + std::to_string(p.object) + " extra.align.initial_model_to_world");
  return p.model_to_world;  // not aligned: the pose is the initial one
}

}  // namespace

std::vector<PosedCar> posed_cars(const data::ObjectPoses& poses, CarMesh which,
                                 const std::function<const data::TriMesh*(int model)>& database_mesh,
                                 const std::function<const data::TriMesh*(int object)>& morphed) {
  std::vector<PosedCar> out;
  for (const auto& p : poses.objects) {
    if (!p.posed) continue;
    PosedCar car;
    car.object = p.object;
    car.name = p.name;
    if (which == CarMesh::Morphed && morphed) {
      if (const data::TriMesh* m = morphed(p.object)) {
        car.mesh = *m;
        out.push_back(std::move(car));
        continue;
      }
      car.fallback = true;
    }
    const data::TriMesh* m = database_mesh ? database_mesh(p.model) : nullptr;
    if (!m) continue;
    const Eigen::Matrix4d T = which == CarMesh::Initial ? initial_pose(p) : p.model_to_world;
    if (!finite(T))
      throw std::invalid_argument("object " + std::to_string(p.object) + " has a singular or non-finite pose");
    car.mesh = {pose_align::transformed(m->vertices, T), m->faces};
    out.push_back(std::move(car));
  }
  return out;
}

data::TriMesh merged(const std::vector<PosedCar>& cars) {
  data::TriMesh all;
  for (const auto& c : cars) {
    const int base = static_cast<int>(all.vertices.size());
    all.vertices.insert(all.vertices.end(), c.mesh.vertices.begin(), c.mesh.vertices.end());
    for (const auto& f : c.mesh.faces) all.faces.emplace_back(f + Eigen::Vector3i::Constant(base));
  }
  return all;
}

cv::Mat car_mask(const std::vector<PosedCar>& cars, const data::Camera& c, int margin_px) {
  cv::Mat mask(c.height, c.width, CV_8U, cv::Scalar(0));
  for (const auto& car : cars) {
    const pose_align::Raster r = pose_align::rasterize(car.mesh.vertices, car.mesh.faces, c);
    if (!r.mask.empty()) mask |= r.mask;
  }
  if (margin_px > 0)
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, {2 * margin_px + 1, 2 * margin_px + 1}));
  return mask;
}

int drop_covered(std::vector<data::SuperpixelLabel>& labels, const cv::Mat& superpixels, const cv::Mat& mask,
                 double cover) {
  if (superpixels.type() != CV_32S || mask.type() != CV_8U || superpixels.size() != mask.size())
    throw std::invalid_argument("drop_covered: superpixel ids (CV_32S) and car mask (CV_8U) of one size needed");
  const std::size_t n = labels.size();
  std::vector<long> total(n, 0), covered(n, 0);
  for (int y = 0; y < superpixels.rows; ++y) {
    const auto* id = superpixels.ptr<std::int32_t>(y);
    const auto* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < superpixels.cols; ++x) {
      if (id[x] < 0 || static_cast<std::size_t>(id[x]) >= n) continue;
      ++total[static_cast<std::size_t>(id[x])];
      if (m[x]) ++covered[static_cast<std::size_t>(id[x])];
    }
  }
  int dropped = 0;
  for (std::size_t s = 0; s < n; ++s) {
    // A superpixel of no pixel has no share; cover 0 drops only those touched.
    if (total[s] == 0 || covered[s] == 0) continue;
    if (static_cast<double>(covered[s]) < cover * static_cast<double>(total[s])) continue;
    if (labels[s].label != data::kLabelNone) ++dropped;
    labels[s].label = data::kLabelNone;
  }
  return dropped;
}

void composite(cv::Mat& image, cv::Mat& coverage, const cv::Mat& car_image, const cv::Mat& car_coverage) {
  if (car_image.size() != image.size() || car_coverage.size() != image.size() || car_image.type() != image.type())
    throw std::invalid_argument("composite: the car pass differs in size or type from the background");
  car_image.copyTo(image, car_coverage);
  if (coverage.empty()) coverage = cv::Mat(image.size(), CV_8U, cv::Scalar(255));
  coverage |= car_coverage;
}

}  // namespace ibrflow::render_mixed
