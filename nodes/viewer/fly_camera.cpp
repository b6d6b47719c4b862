#include "ibrflow/viewer/fly_camera.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ibrflow::viewer {

FlyCamera::FlyCamera(const data::Camera& start, double scale) : cam_(start) { set_scale(scale); }

void FlyCamera::set_scale(double s) {
  scale_ = std::isfinite(s) && s > 0 ? s : 1.0;
}

void FlyCamera::move(const Eigen::Vector3d& step) {
  if (!step.allFinite()) return;
  // x_c = R x_w + t: moving the centre by R^T step in the world shifts t by -step.
  cam_.t -= step;
}

void FlyCamera::turn(double yaw, double pitch) {
  if (!std::isfinite(yaw) || !std::isfinite(pitch)) return;
  const Eigen::Vector3d c = cam_.centre();
  // Rotations in the camera frame: R' = Q R, centre kept.
  const Eigen::Matrix3d Q = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  Eigen::Matrix3d R = Q * cam_.R;
  // Re-orthonormalise: many small turns must not drift into a shear.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  cam_.R = R;
  cam_.t = -R * c;
}

void FlyCamera::snap(const data::Camera& c) { cam_ = c; }

int nearest_camera(const std::vector<data::Camera>& cams, const data::Camera& c) {
  int best = 0;
  double bd = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = c.centre();
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const double d = (cams[i].centre() - p).squaredNorm();
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

double camera_spacing(const std::vector<data::Camera>& cams) {
  std::vector<double> d;
  for (std::size_t i = 1; i < cams.size(); ++i)
    d.push_back((cams[i].centre() - cams[i - 1].centre()).norm());
  if (d.empty()) return 1.0;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  const double m = d[d.size() / 2];
  return std::isfinite(m) && m > 1e-9 ? m : 1.0;
}

}  // namespace ibrflow::viewer
