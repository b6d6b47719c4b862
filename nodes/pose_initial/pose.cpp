#include "ibrflow/pose_initial/pose.h"

#include "ibrflow/cad_retrieve/retrieve.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>

namespace ibrflow::pose_initial {

constexpr double kPi = 3.14159265358979323846;

bool nearest_point(const std::vector<Eigen::Vector3d>& o, const std::vector<Eigen::Vector3d>& d, Eigen::Vector3d& x) {
  if (o.size() != d.size() || o.size() < 2) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < o.size(); ++i) {
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d[i] * d[i].transpose();
    A += P;
    b += P * o[i];
  }
  // Near-parallel rays leave one direction unconstrained: refuse rather
  // than return a point at the far end of it.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (!(eig.eigenvalues().minCoeff() > 1e-6 * static_cast<double>(o.size()))) return false;
  x = A.ldlt().solve(b);
  return x.allFinite();
}

std::optional<double> ground_height(const data::Scene& scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& up,
                                    double radius) {
  std::vector<double> h;
  for (const auto& p : scene.points) {
    const Eigen::Vector3d d = p.X - centre;
    const double along = d.dot(up);
    if ((d - along * up).norm() <= radius) h.push_back(p.X.dot(up));
  }
  if (h.size() < 10) return std::nullopt;
  const auto at = h.begin() + static_cast<std::ptrdiff_t>(h.size() / 10);
  std::nth_element(h.begin(), at, h.end());
  return *at;
}

Eigen::Matrix4d pose_matrix(const Eigen::Vector3d& t, double yaw_deg, double s, const Eigen::Vector3d& up,
                            const Eigen::Vector3d& e1, const Eigen::Vector3d& e2) {
  const double y = yaw_deg * kPi / 180;
  const Eigen::Vector3d x = std::cos(y) * e1 + std::sin(y) * e2;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 0) = s * x;
  m.block<3, 1>(0, 1) = s * up.cross(x);
  m.block<3, 1>(0, 2) = s * up;
  m.block<3, 1>(0, 3) = t;
  return m;
}

data::Box projected_box(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix4d& T, const data::Camera& c) {
  data::Box b{1e300, 1e300, -1e300, -1e300};
  for (const auto& p : points) {
    Eigen::Vector2d px;
    if (!c.project(T.block<3, 3>(0, 0) * p + T.block<3, 1>(0, 3), px)) return {};
    b = {std::min(b.x0, px.x()), std::min(b.y0, px.y()), std::max(b.x1, px.x()), std::max(b.y1, px.y())};
  }
  return points.empty() ? data::Box{} : b;
}

data::ObjectPoses pose_objects(const data::ObjectPoses& poses, const data::Detections& det, const data::Scene& scene,
                               const std::vector<std::vector<Eigen::Vector3d>>& model_points,
                               const std::vector<Eigen::Vector3d>& model_dims, const PoseOptions& o) {
  data::ObjectPoses out = poses;
  const Eigen::Vector3d up = cad_retrieve::scene_up(scene);
  Eigen::Vector3d e1, e2;
  cad_retrieve::ground_basis(up, e1, e2);
  std::map<std::string, int> cam_of;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) cam_of[scene.cameras[i].name] = static_cast<int>(i);
  for (auto& p : out.objects) {
    p.posed = false;
    if (p.model < 0 || p.model >= static_cast<int>(model_points.size())) {
      p.extra["pose_note"] = "no retrieved model";
      continue;
    }
    std::vector<ViewBox> boxes;
    for (const auto& v : det.views) {
      const auto cam = cam_of.find(v.view);
      if (cam == cam_of.end()) continue;
      const data::Camera& c = scene.cameras[static_cast<std::size_t>(cam->second)];
      for (const auto& b : v.boxes) {
        if (b.object != p.object || b.inferred) continue;
        ViewBox vb;
        vb.camera = cam->second;
        vb.box = b.box;
        constexpr double kMargin = 1.5;  // px: a box edge this near the border may be the image's, not the car's
        vb.cut[0] = b.box.x0 <= kMargin;
        vb.cut[1] = b.box.y0 <= kMargin;
        vb.cut[2] = b.box.x1 >= c.width - kMargin;
        vb.cut[3] = b.box.y1 >= c.height - kMargin;
        boxes.push_back(vb);
      }
    }
    const double yaw = p.extra.value("yaw_deg", 0.0);
    const PoseResult r = pose_object(model_points[static_cast<std::size_t>(p.model)],
                                     model_dims[static_cast<std::size_t>(p.model)], yaw, boxes, scene, up, o);
    p.extra["pose"] = {{"views", boxes.size()},      {"edges", r.edges},     {"edges_ignored", r.edges_ignored},
                       {"iterations", r.iterations}, {"yaw_deg", r.yaw_deg}, {"note", r.note}};
    if (!r.ok) continue;
    p.posed = true;
    p.scale = r.scale;
    p.residual = r.residual;
    p.model_to_world = pose_matrix(r.t, r.yaw_deg, r.scale, up, e1, e2);
  }
  return out;
}

}  // namespace ibrflow::pose_initial
