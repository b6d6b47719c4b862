// The refinement of pose_object with Ceres (kept in this file: ceres.h brings
// glog's macros).
#include "ibrflow/pose_initial/pose.h"

#include "ibrflow/cad_retrieve/retrieve.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

namespace ibrflow::pose_initial {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The projected model box against one detected box: four edge residuals in
// units of the box height, zero for edges cut by the image border.
struct BoxEdges {
  const std::vector<Eigen::Vector3d>* points;
  data::Camera cam;
  data::Box box;
  bool cut[4];
  Eigen::Vector3d up, e1, e2;

  template <class T>
  bool operator()(const T* t, const T* yaw, const T* log_scale, T* r) const {
    using std::cos, std::exp, std::sin;
    const T s = exp(log_scale[0]), c = cos(yaw[0]), sn = sin(yaw[0]);
    // x = c e1 + s e2; y = up x x = c e2 - s e1.
    T lo[2] = {T(1e300), T(1e300)}, hi[2] = {T(-1e300), T(-1e300)};
    for (const auto& p : *points) {
      T w[3];
      for (int k = 0; k < 3; ++k)
        w[k] =
            t[k] + s * (T(p.x()) * (c * e1[k] + sn * e2[k]) + T(p.y()) * (c * e2[k] - sn * e1[k]) + T(p.z() * up[k]));
      T xc[3];
      for (int k = 0; k < 3; ++k)
        xc[k] = T(cam.R(k, 0)) * w[0] + T(cam.R(k, 1)) * w[1] + T(cam.R(k, 2)) * w[2] + T(cam.t[k]);
      // A vertex behind the camera (a poor start, a car beside the lens):
      // projected from just in front, its edge error is large but finite,
      // so the robust loss discounts it instead of the solve failing.
      if (!(xc[2] > T(1e-3))) xc[2] = T(1e-3);
      const T u = T(cam.fx) * xc[0] / xc[2] + T(cam.cx), v = T(cam.fy) * xc[1] / xc[2] + T(cam.cy);
      if (u < lo[0]) lo[0] = u;
      if (v < lo[1]) lo[1] = v;
      if (u > hi[0]) hi[0] = u;
      if (v > hi[1]) hi[1] = v;
    }
    const double h = std::max(box.height(), 1.0);
    const T edge[4] = {lo[0] - T(box.x0), lo[1] - T(box.y0), hi[0] - T(box.x1), hi[1] - T(box.y1)};
    for (int k = 0; k < 4; ++k) r[k] = cut[k] ? T(0) : edge[k] / T(h);
    return true;
  }
};

// The model's base on the ground: its origin's height along up.
struct OnGround {
  Eigen::Vector3d up;
  double ground, sigma;
  template <class T>
  bool operator()(const T* t, T* r) const {
    r[0] = (t[0] * up[0] + t[1] * up[1] + t[2] * up[2] - T(ground)) / T(sigma);
    return true;
  }
};

struct YawPrior {
  double yaw0, sigma;
  template <class T>
  bool operator()(const T* yaw, T* r) const {
    // The difference wrapped to (-pi, pi].
    T d = yaw[0] - T(yaw0);
    const T two_pi = T(2 * kPi);
    while (d > T(kPi)) d -= two_pi;
    while (d <= T(-kPi)) d += two_pi;
    r[0] = d / T(sigma);
    return true;
  }
};

}  // namespace

namespace {

bool whole(const ViewBox& b) { return !b.cut[0] && !b.cut[1] && !b.cut[2] && !b.cut[3]; }

PoseResult fit(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& dims, double yaw_deg,
               const std::vector<ViewBox>& boxes, const data::Scene& scene, const Eigen::Vector3d& up,
               const PoseOptions& o) {
  PoseResult res;
  res.yaw_deg = yaw_deg;
  if (boxes.empty()) {
    res.note = "no detected box";
    return res;
  }
  if (points.empty() || !(dims.z() > 0)) {
    res.note = "the model has no vertices or no height";
    return res;
  }
  Eigen::Vector3d e1, e2;
  cad_retrieve::ground_basis(up, e1, e2);
  // Position: the point nearest to the box-centre rays of the whole boxes
  // (a cut box's centre is not the car's: it lies towards the image's
  // middle), of all boxes when fewer than two are whole; one view (or
  // parallel rays): along its ray at the distance a metric model would be.
  std::vector<Eigen::Vector3d> origins, dirs, whole_origins, whole_dirs;
  for (const auto& b : boxes) {
    const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(b.camera));
    const Eigen::Vector2d m = b.box.centre();
    origins.push_back(c.centre());
    dirs.push_back(c.ray(m.x(), m.y()));
    if (whole(b)) {
      whole_origins.push_back(origins.back());
      whole_dirs.push_back(dirs.back());
    }
  }
  Eigen::Vector3d X;
  if (!nearest_point(whole_origins, whole_dirs, X) && !nearest_point(origins, dirs, X)) {
    const auto& b = boxes.front();
    const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(b.camera));
    const double z = c.fy * dims.z() / std::max(b.box.height(), 1.0);
    X = origins.front() + dirs.front() * z / std::max(dirs.front().dot(c.R.row(2).transpose()), 1e-6);
    res.note = "one view or parallel rays: distance from the box height";
  }
  std::vector<double> ratios;
  for (const auto& b : boxes) {
    const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(b.camera));
    const double z = c.to_camera(X).z();
    if (z > 0 && !b.cut[1] && !b.cut[3]) ratios.push_back(b.box.height() * z / (c.fy * dims.z()));
  }
  double s = 1.0;
  if (o.free_scale && !ratios.empty()) {
    std::nth_element(ratios.begin(), ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2), ratios.end());
    s = std::clamp(ratios[ratios.size() / 2], 1e-6, 1e6);
  }
  double t[3];
  const Eigen::Vector3d t0 = X - up * (0.5 * s * dims.z());
  for (int k = 0; k < 3; ++k) t[k] = t0[k];
  double yaw = yaw_deg * kPi / 180, log_scale = std::log(s);
  ceres::Problem problem;
  for (const auto& b : boxes) {
    auto* f = new BoxEdges{&points, scene.cameras.at(static_cast<std::size_t>(b.camera)),
                           b.box,   {b.cut[0], b.cut[1], b.cut[2], b.cut[3]},
                           up,      e1,
                           e2};
    for (bool c : b.cut) (c ? res.edges_ignored : res.edges) += 1;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BoxEdges, 4, 3, 1, 1>(f),
                             new ceres::CauchyLoss(o.loss_scale), t, &yaw, &log_scale);
  }
  if (res.edges == 0) {
    // Nothing pins the model: every box is the whole image.
    res.note = "every box edge lies on the image border";
    return res;
  }
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<YawPrior, 1, 1>(new YawPrior{yaw, std::max(o.yaw_prior_deg, 0.1) * kPi / 180}),
      nullptr, &yaw);
  if (o.ground) {
    res.ground = ground_height(scene, X, up, std::max(dims.x(), dims.y()) * s);
    if (res.ground) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OnGround, 1, 3>(
                                   new OnGround{up, *res.ground, std::max(o.ground_sigma, 1e-6) * dims.z() * s}),
                               nullptr, t);
    } else {
      res.note = "too few scene points under the object for its ground";
    }
  }
  if (!o.free_scale) problem.SetParameterBlockConstant(&log_scale);
  ceres::Solver::Options so;
  so.max_num_iterations = o.max_iterations;
  so.linear_solver_type = ceres::DENSE_QR;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    res.note = "the solver failed: " + summary.message;
    return res;
  }
  res.ok = true;
  res.t = {t[0], t[1], t[2]};
  res.yaw_deg = std::fmod(yaw * 180 / kPi + 720.0, 360.0);
  res.scale = std::exp(log_scale);
  // RMS of the edge residuals actually used, in box heights.
  double sum = 0;
  int n = 0;
  for (const auto& b : boxes) {
    const data::Box pb = projected_box(points, pose_matrix(res.t, res.yaw_deg, res.scale, up, e1, e2),
                                       scene.cameras.at(static_cast<std::size_t>(b.camera)));
    const double e[4] = {pb.x0 - b.box.x0, pb.y0 - b.box.y0, pb.x1 - b.box.x1, pb.y1 - b.box.y1};
    for (int k = 0; k < 4; ++k)
      if (!b.cut[k]) sum += std::pow(e[k] / std::max(b.box.height(), 1.0), 2), ++n;
  }
  res.residual = n ? std::sqrt(sum / n) : 0.0;
  return res;
}

}  // namespace

PoseResult pose_object(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& dims, double yaw_deg,
                       const std::vector<ViewBox>& boxes, const data::Scene& scene, const Eigen::Vector3d& up,
                       const PoseOptions& o) {
  // Boxes cut by the border are the ones grouping can join to the wrong car
  // (their centre says little), and their one or two free edges still pull
  // the fit: pose from the whole boxes, then keep the cut boxes whose free
  // edges agree with it, and fit again with them.
  std::vector<ViewBox> whole_boxes, cut_boxes;
  for (const auto& b : boxes) (whole(b) ? whole_boxes : cut_boxes).push_back(b);
  if (whole_boxes.empty() || cut_boxes.empty()) return fit(points, dims, yaw_deg, boxes, scene, up, o);
  const PoseResult first = fit(points, dims, yaw_deg, whole_boxes, scene, up, o);
  if (!first.ok) return fit(points, dims, yaw_deg, boxes, scene, up, o);
  Eigen::Vector3d e1, e2;
  cad_retrieve::ground_basis(up, e1, e2);
  const Eigen::Matrix4d M = pose_matrix(first.t, first.yaw_deg, first.scale, up, e1, e2);
  std::vector<ViewBox> kept = whole_boxes;
  int dropped = 0;
  for (const auto& b : cut_boxes) {
    const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(b.camera));
    const data::Box pb = projected_box(points, M, c);
    const double e[4] = {pb.x0 - b.box.x0, pb.y0 - b.box.y0, pb.x1 - b.box.x1, pb.y1 - b.box.y1};
    bool agrees = !pb.empty() && data::iou(data::clip(pb, c.width, c.height), b.box) >= o.cut_box_iou;
    for (int k = 0; k < 4 && agrees; ++k)
      if (!b.cut[k] && std::abs(e[k]) > o.cut_box_tolerance * std::max(b.box.height(), 1.0)) agrees = false;
    if (agrees)
      kept.push_back(b);
    else
      ++dropped;
  }
  PoseResult res = kept.size() == whole_boxes.size() ? first : fit(points, dims, first.yaw_deg, kept, scene, up, o);
  if (!res.ok) res = first;
  if (dropped > 0)
    res.note += (res.note.empty() ? "" : "; ") + std::to_string(dropped) +
                " cut box(es) disagreeing with the whole ones dropped";
  return res;
}

}  // namespace ibrflow::pose_initial
