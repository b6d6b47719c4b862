#include "ibrflow/pose_align/align.h"

#include "ibrflow/pose_align/match.h"

#include <ceres/ceres.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace ibrflow::pose_align {

namespace {

using Vec3 = Eigen::Vector3d;

// The pose update of one solve, about the object's centre c:
// X' = c + exp(log_scale) * q * (X - c) + dt. Rotating about the centre
// rather than the scene's origin keeps rotation and translation apart.
template <class T>
Eigen::Matrix<T, 3, 1> moved(const T* q, const T* dt, const T* log_scale, const Vec3& c, const Vec3& y) {
  const Eigen::Map<const Eigen::Quaternion<T>> Q(q);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> D(dt);
  return c.cast<T>() + ceres::exp(log_scale[0]) * (Q * y.cast<T>()) + D;
}

// E_edge (Eq. 4.6) as the distance along the silhouette normal from the
// projected mesh point to its edge pixel: points may slide along the edge,
// which the normal search cannot pin down. In px of the full views.
struct EdgeCost {
  Vec3 c, y;
  data::Camera cam;
  Eigen::Vector2d target, normal;
  double to_full = 1;
  template <class T>
  bool operator()(const T* q, const T* dt, const T* ls, T* r) const {
    const Eigen::Matrix<T, 3, 1> X = moved(q, dt, ls, c, y);
    const Eigen::Matrix<T, 3, 1> xc = cam.R.cast<T>() * X + cam.t.cast<T>();
    if (!(xc.z() > T(1e-9))) {
      r[0] = T(0);
      return true;
    }
    const T u = T(cam.fx) * xc.x() / xc.z() + T(cam.cx), v = T(cam.fy) * xc.y() / xc.z() + T(cam.cy);
    r[0] = (T(normal.x()) * (u - T(target.x())) + T(normal.y()) * (v - T(target.y()))) * T(to_full);
    return true;
  }
};

// E_3D (Eq. 4.4): a visible mesh point to the MVS point on its ray, in px
// at its depth (focal / z), so both terms share one unit and one loss.
struct PointCost {
  Vec3 c, y, target;
  double px_per_unit = 1;
  template <class T>
  bool operator()(const T* q, const T* dt, const T* ls, T* r) const {
    const Eigen::Matrix<T, 3, 1> X = moved(q, dt, ls, c, y);
    for (int k = 0; k < 3; ++k) r[k] = (X[k] - T(target[k])) * T(px_per_unit);
    return true;
  }
};

struct Pair3 {
  int view = 0;
  Vec3 X, target;
  double px_per_unit = 1;
};

// Each subsampled model vertex visible in a view (in front of the raster's
// depth) paired with the scene point whose projection is nearest in depth
// within one pixel of it: the MVS point on its line of view.
// The scene points seen by one view: per pixel the nearest point's index
// (-1: none) and every point's depth. The points and cameras are fixed, so
// this is made once per view, not per round.
struct PointDepths {
  cv::Mat index;  // CV_32S
  std::vector<double> depth;
};

PointDepths point_depths(const std::vector<Vec3>& points, const data::Camera& c) {
  PointDepths d{cv::Mat(c.height, c.width, CV_32S, cv::Scalar(-1)), std::vector<double>(points.size(), 0)};
  for (std::size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d p;
    if (!c.project(points[i], p, &d.depth[i])) continue;
    const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    if (x < 0 || y < 0 || x >= c.width || y >= c.height) continue;
    int& s = d.index.at<int>(y, x);
    if (s < 0 || d.depth[i] < d.depth[static_cast<std::size_t>(s)]) s = static_cast<int>(i);
  }
  return d;
}

std::vector<Pair3> pairs_3d(const std::vector<Vec3>& verts, const std::vector<Vec3>& points,
                            const std::vector<PointDepths>& seen, const std::vector<ViewState>& views, double length,
                            const AlignOptions& o, std::vector<int>& per_view) {
  std::vector<Pair3> out;
  per_view.assign(views.size(), 0);
  if (points.empty()) return out;
  const double reject = o.outlier_length * length, slack = 0.02 * length;
  for (std::size_t vi = 0; vi < views.size(); ++vi) {
    const ViewState& v = views[vi];
    if (!v.image || v.raster.box.empty()) continue;
    const data::Camera& c = v.image->camera;
    const cv::Mat& zbuf = seen[vi].index;
    const std::vector<double>& depth = seen[vi].depth;
    for (const Vec3& X : verts) {
      Eigen::Vector2d p;
      double z;
      if (!c.project(X, p, &z)) continue;
      const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
      if (x < 0 || y < 0 || x >= c.width || y >= c.height) continue;
      const float zr = v.raster.depth.at<float>(y, x);
      if (!(zr > 0) || z > zr + slack) continue;             // hidden behind the model itself
      if (v.contour_distance.at<float>(y, x) < 2) continue;  // grazing: its pixel straddles the outline
      int best = -1;
      double bd = std::numeric_limits<double>::infinity();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= c.width || yy >= c.height) continue;
          const int s = zbuf.at<int>(yy, xx);
          if (s >= 0 && std::abs(depth[static_cast<std::size_t>(s)] - z) < bd)
            bd = std::abs(depth[static_cast<std::size_t>(s)] - z), best = s;
        }
      if (best < 0) continue;
      const Vec3& P = points[static_cast<std::size_t>(best)];
      if ((P - X).norm() > reject) continue;
      out.push_back({static_cast<int>(vi), X, P, c.fx / o.scale / std::max(z, 1e-9)});
      ++per_view[vi];
    }
  }
  return out;
}

// Area-weighted points on the model's surface (fixed seed): a CAD car's
// vertices crowd at its corners and edges, where a line of view grazes the
// surface and meets whatever lies behind it.
std::vector<Vec3> surface_samples(const data::TriMesh& m, int n) {
  std::vector<double> cum;
  double total = 0;
  for (const auto& f : m.faces) {
    const bool ok = (f.array() >= 0).all() && (f.array() < static_cast<int>(m.vertices.size())).all();
    const double a =
        ok ? 0.5 * (m.vertices[static_cast<std::size_t>(f[1])] - m.vertices[static_cast<std::size_t>(f[0])])
                       .cross(m.vertices[static_cast<std::size_t>(f[2])] - m.vertices[static_cast<std::size_t>(f[0])])
                       .norm()
           : 0.0;
    total += std::isfinite(a) ? a : 0.0;
    cum.push_back(total);
  }
  std::vector<Vec3> out;
  if (!(total > 0)) return out;
  cv::RNG rng(12345);
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform(0.0, total);
    const auto f = m.faces[static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), u) - cum.begin())];
    const double r1 = std::sqrt(rng.uniform(0.0, 1.0)), r2 = rng.uniform(0.0, 1.0);
    out.push_back((1 - r1) * m.vertices[static_cast<std::size_t>(f[0])] +
                  r1 * (1 - r2) * m.vertices[static_cast<std::size_t>(f[1])] +
                  r1 * r2 * m.vertices[static_cast<std::size_t>(f[2])]);
  }
  return out;
}

double edge_error(const EdgeMatch& m, const data::Camera& c, const Eigen::Matrix4d& step, double to_full) {
  const Vec3 X = (step * m.X.homogeneous()).head<3>();
  Eigen::Vector2d p;
  if (!c.project(X, p)) return 0;
  return m.normal.dot(p - m.target) * to_full;
}

}  // namespace

double rotation_deg(const Eigen::Matrix3d& R) {
  const double c = std::clamp((R.trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

ViewImage prepare_view(const cv::Mat& bgr, const data::Camera& c, const AlignOptions& o) {
  ViewImage v;
  v.name = c.name;
  v.camera = scaled_camera(c, o.scale);
  cv::resize(bgr, v.bgr, {v.camera.width, v.camera.height}, 0, 0, cv::INTER_AREA);
  cv::Mat grey;
  cv::cvtColor(v.bgr, grey, cv::COLOR_BGR2GRAY);
  cv::GaussianBlur(grey, grey, {0, 0}, 1.0);
  cv::Canny(grey, v.edges, o.canny_low, o.canny_high, 3, true);
  cv::Sobel(grey, v.gx, CV_32F, 1, 0);
  cv::Sobel(grey, v.gy, CV_32F, 0, 1);
  return v;
}

ObjectViews::ObjectViews(const data::Scene& scene, std::function<cv::Mat(int)> image, const AlignOptions& o)
    : scene_(scene), image_(std::move(image)), options_(o) {
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) camera_of_[scene.cameras[i].name] = static_cast<int>(i);
}

std::vector<const ViewImage*> ObjectViews::of(const data::Detections& det, int object) {
  std::set<int> cams;
  for (const auto& v : det.views)
    if (const auto c = camera_of_.find(v.view); c != camera_of_.end())
      for (const auto& b : v.boxes)
        if (b.object == object) cams.insert(c->second);
  std::vector<const ViewImage*> views;
  for (int c : cams) {
    auto it = prepared_.find(c);
    if (it == prepared_.end())
      it = prepared_.emplace(c, prepare_view(image_(c), scene_.cameras[static_cast<std::size_t>(c)], options_)).first;
    views.push_back(&it->second);
  }
  return views;
}

AlignResult align_object(const data::TriMesh& model, double length, const Eigen::Matrix4d& model_to_world,
                         const std::vector<const ViewImage*>& views, const std::vector<Vec3>& points,
                         const AlignOptions& o, const std::function<void()>& check_cancel) {
  AlignResult res;
  res.model_to_world = model_to_world;
  const Eigen::Matrix3d A0 = model_to_world.topLeftCorner<3, 3>();
  const double det0 = A0.determinant();
  res.scale = std::cbrt(std::abs(det0));
  if (model.vertices.empty() || model.faces.empty()) {
    res.note = "the model mesh is empty";
    return res;
  }
  if (!(det0 > 0) || !(length > 0) || !std::isfinite(det0)) {
    res.note =
        "the input pose is degenerate (scale " + std::to_string(res.scale) + ", length " + std::to_string(length) + ")";
    return res;
  }
  Vec3 lo = model.vertices.front(), hi = lo;
  for (const Vec3& v : model.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const Vec3 centre_model = 0.5 * (lo + hi);
  const std::vector<Vec3> sample = surface_samples(model, o.max_vertices);

  Eigen::Matrix4d T = model_to_world;
  const Vec3 start_centre = (T * centre_model.homogeneous()).head<3>();
  const double to_full = 1.0 / o.scale;
  std::vector<ViewState> states(views.size());
  std::vector<EdgeMatch> kept;
  std::vector<Pair3> pairs;
  // The MVS points join once the silhouettes have converged: paired along
  // lines of view from a pose 10 % off, a vertex over the car's border meets
  // the street behind it, and those pairs pull harder than the edges.
  const bool any_points = o.weight_3d > 0 && !points.empty();
  bool with_points = false;
  std::vector<PointDepths> seen;  // per view, once the points join
  for (int round = 0; round < o.rounds; ++round) {
    if (check_cancel) check_cancel();
    const double scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
    const double L = length * scale;
    const std::vector<Vec3> world = transformed(model.vertices, T), wsample = transformed(sample, T);
    std::vector<EdgeMatch> all;
    res.views.assign(views.size(), {});
    for (std::size_t v = 0; v < views.size(); ++v) {
      res.views[v].view = views[v]->name;
      states[v] = view_state(*views[v], world, model.faces, o);
      const auto m = match_view(states[v], static_cast<int>(v), o, &res.views[v].candidates);
      res.views[v].contour = static_cast<int>(states[v].contour.size());
      all.insert(all.end(), m.begin(), m.end());
    }
    std::vector<int> dropped(views.size(), 0);
    kept = o.vote ? vote(all, states, o, dropped) : all;
    std::vector<int> per_view(views.size(), 0);
    pairs.clear();
    if (with_points) {
      if (seen.empty())
        for (const ViewImage* v : views) seen.push_back(point_depths(points, v->camera));
      pairs = pairs_3d(wsample, points, seen, states, L, o, per_view);
    }
    for (std::size_t v = 0; v < views.size(); ++v) {
      res.views[v].voted_out = dropped[v];
      res.views[v].pairs_3d = per_view[v];
      res.views[v].matched = 0;
    }
    for (const auto& m : kept) ++res.views[static_cast<std::size_t>(m.view)].matched;
    const int n = static_cast<int>(kept.size() + pairs.size());
    if (n < o.min_matches) {
      res.note = "round " + std::to_string(round + 1) + ": " + std::to_string(kept.size()) + " edge matches and " +
                 std::to_string(pairs.size()) + " 3D pairs, fewer than min_matches " + std::to_string(o.min_matches);
      break;
    }
    const Vec3 c = (T * centre_model.homogeneous()).head<3>();
    double q[4] = {0, 0, 0, 1}, dt[3] = {0, 0, 0}, ls[1] = {0};
    ceres::Problem problem;
    for (const auto& m : kept) {
      auto* cost = new ceres::AutoDiffCostFunction<EdgeCost, 1, 4, 3, 1>(
          new EdgeCost{c, m.X - c, views[static_cast<std::size_t>(m.view)]->camera, m.target, m.normal, to_full});
      problem.AddResidualBlock(cost, new ceres::HuberLoss(o.loss_px), q, dt, ls);
    }
    for (const auto& p : pairs) {
      auto* cost = new ceres::AutoDiffCostFunction<PointCost, 3, 4, 3, 1>(
          new PointCost{c, p.X - c, p.target, o.weight_3d * p.px_per_unit});
      problem.AddResidualBlock(cost, new ceres::HuberLoss(o.loss_px), q, dt, ls);
    }
    problem.SetManifold(q, new ceres::EigenQuaternionManifold);
    if (!o.free_scale) problem.SetParameterBlockConstant(ls);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.solver_iterations;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    const Eigen::Matrix3d dR = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
    const double ds = std::exp(ls[0]);
    const Vec3 D(dt[0], dt[1], dt[2]);
    if (!std::isfinite(ds) || !D.allFinite() || !dR.allFinite()) {
      res.note = "round " + std::to_string(round + 1) + ": the solve diverged";
      break;
    }
    const double step_len = D.norm() / L, step_deg = rotation_deg(dR);
    if (step_len > o.max_step_length || step_deg > o.max_step_deg) {
      res.note = "round " + std::to_string(round + 1) + " would move the car " + std::to_string(step_len) +
                 " lengths and " + std::to_string(step_deg) + " deg: refused, the previous pose kept";
      break;
    }
    Eigen::Matrix4d step = Eigen::Matrix4d::Identity();
    step.topLeftCorner<3, 3>() = ds * dR;
    step.topRightCorner<3, 1>() = c + D - ds * dR * c;
    T = step * T;
    res.ok = true;
    res.rounds = round + 1;
    std::vector<double> sq(views.size(), 0);
    std::vector<int> cnt(views.size(), 0);
    double sum = 0;
    for (const auto& m : kept) {
      const double e = edge_error(m, views[static_cast<std::size_t>(m.view)]->camera, step, to_full);
      sq[static_cast<std::size_t>(m.view)] += e * e;
      ++cnt[static_cast<std::size_t>(m.view)];
      sum += e * e;
    }
    for (std::size_t v = 0; v < views.size(); ++v) res.views[v].edge_rms_px = cnt[v] ? std::sqrt(sq[v] / cnt[v]) : 0.0;
    res.edge_rms_px = kept.empty() ? 0.0 : std::sqrt(sum / kept.size());
    double s3 = 0;
    for (const auto& p : pairs) s3 += ((step * p.X.homogeneous()).head<3>() - p.target).squaredNorm();
    res.rms_3d = pairs.empty() ? 0.0 : std::sqrt(s3 / pairs.size());
    res.matches = static_cast<int>(kept.size());
    res.pairs_3d = static_cast<int>(pairs.size());
    if (step_deg < o.converge_deg && step_len < o.converge_length && std::abs(ls[0]) < o.converge_length) {
      if (any_points && !with_points) {
        with_points = true;
        continue;
      }
      res.converged = true;
      break;
    }
  }
  res.model_to_world = T;
  res.scale = std::cbrt(T.topLeftCorner<3, 3>().determinant());
  const Eigen::Matrix3d R1 = T.topLeftCorner<3, 3>() / res.scale, R0 = A0 / std::cbrt(det0);
  res.rotated_deg = rotation_deg(R1 * R0.transpose());
  res.moved_length = ((T * centre_model.homogeneous()).head<3>() - start_centre).norm() / (length * std::cbrt(det0));
  return res;
}

}  // namespace ibrflow::pose_align
