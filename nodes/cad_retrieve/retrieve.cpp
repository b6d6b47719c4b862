#include "ibrflow/cad_retrieve/retrieve.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace ibrflow::cad_retrieve {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}

// The database's viewpoints as a grid: per elevation, azimuths ascending.
struct Grid {
  std::vector<double> elevations;
  std::vector<std::vector<std::pair<double, int>>> azimuths;  // per elevation: (azimuth, view index)

  explicit Grid(const std::vector<cad_database::Viewpoint>& views) {
    std::map<double, std::vector<std::pair<double, int>>> by;
    for (const auto& v : views) by[v.elevation_deg].push_back({wrap360(v.azimuth_deg), v.index});
    for (auto& [e, list] : by) {
      std::sort(list.begin(), list.end());
      elevations.push_back(e);
      azimuths.push_back(list);
    }
  }
  // The two elevation levels nearest to `e` (one when there is one level).
  std::vector<int> levels_near(double e) const {
    std::vector<int> idx(elevations.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int a, int b) {
      return std::abs(elevations[static_cast<std::size_t>(a)] - e) <
             std::abs(elevations[static_cast<std::size_t>(b)] - e);
    });
    idx.resize(std::min<std::size_t>(2, idx.size()));
    return idx;
  }
  // Bracketing views of azimuth `a` at level `l` and the weight of the second.
  void bracket(int l, double a, int& v0, int& v1, double& w) const {
    const auto& list = azimuths[static_cast<std::size_t>(l)];
    a = wrap360(a);
    auto it = std::upper_bound(list.begin(), list.end(), std::make_pair(a, 1 << 30));
    const auto& hi = it == list.end() ? list.front() : *it;
    const auto& lo = it == list.begin() ? list.back() : *(it - 1);
    double span = wrap360(hi.first - lo.first);
    if (span == 0) span = 360;
    w = wrap360(a - lo.first) / span;
    v0 = lo.second, v1 = hi.second;
  }
};

struct ViewQuery {
  int det_view = 0, camera = 0;
  Bearing bearing;
  std::vector<int> levels;  // the database elevations nearest to the bearing's
  cv::Mat similarity;       // 1 x (models * views)
};

}  // namespace

Eigen::Vector3d scene_up(const data::Scene& scene) {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const auto& c : scene.cameras) up -= c.R.row(1).transpose();
  if (!(up.norm() > 1e-9)) return Eigen::Vector3d::UnitZ();
  return up.normalized();
}

void ground_basis(const Eigen::Vector3d& up, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  // The world axis least aligned with up, so Z-up scenes measure from +X.
  Eigen::Vector3d a = Eigen::Vector3d::UnitX();
  if (std::abs(up.x()) > std::abs(up.y()) + 1e-12 && std::abs(up.x()) > std::abs(up.z()) + 1e-12)
    a = std::abs(up.y()) < std::abs(up.z()) ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
  e1 = (a - a.dot(up) * up).normalized();
  e2 = up.cross(e1);
}

Bearing bearing(const data::Camera& c, const Eigen::Vector3d& centre, const Eigen::Vector3d& up) {
  Eigen::Vector3d e1, e2;
  ground_basis(up, e1, e2);
  const Eigen::Vector3d v = c.centre() - centre;
  Bearing b;
  if (!(v.norm() > 0)) return b;
  b.elevation_deg = std::asin(std::clamp(v.dot(up) / v.norm(), -1.0, 1.0)) * 180 / kPi;
  b.azimuth_deg = wrap360(std::atan2(v.dot(e2), v.dot(e1)) * 180 / kPi);
  return b;
}

cv::Mat Whitening::apply(const cv::Mat& rows) const {
  cv::Mat out = rows.clone();
  if (!mean.empty())
    for (int r = 0; r < out.rows; ++r) out.row(r) -= mean;
  if (!transform.empty()) out = out * transform;
  for (int r = 0; r < out.rows; ++r) {
    const double n = cv::norm(out.row(r));
    if (n > 0) out.row(r) /= n;
  }
  return out;
}

Whitening fit_whitening(const cv::Mat& d, const RetrieveOptions& o) {
  Whitening w;
  if (o.whiten == "none" || d.rows == 0) return w;
  cv::reduce(d, w.mean, 0, cv::REDUCE_AVG);
  if (o.whiten == "mean") return w;
  if (o.whiten != "lda") throw std::invalid_argument("whiten must be none, mean or lda, not '" + o.whiten + "'");
  cv::Mat cov, mu;
  cv::calcCovarMatrix(d, cov, mu, cv::COVAR_NORMAL | cv::COVAR_ROWS | cv::COVAR_SCALE, CV_64F);
  // Shrunk towards its diagonal: renders are fewer than dimensions.
  const cv::Mat diag = cv::Mat::diag(cov.diag());
  cov = (1 - o.shrinkage) * cov + o.shrinkage * diag + 1e-6 * cv::Mat::eye(cov.size(), CV_64F);
  cv::Mat evals, evecs;
  cv::eigen(cov, evals, evecs);
  cv::Mat scale(evals.rows, 1, CV_64F);
  for (int i = 0; i < evals.rows; ++i) scale.at<double>(i) = 1.0 / std::sqrt(std::max(evals.at<double>(i), 1e-9));
  cv::Mat t = evecs.t() * cv::Mat::diag(scale) * evecs;
  t.convertTo(w.transform, CV_32F);
  return w;
}

data::ObjectPoses retrieve(const data::Detections& det, const data::Scene& scene, const std::vector<cv::Mat>& images,
                           const cad_database::Database& db, const RetrieveOptions& o) {
  data::ObjectPoses out;
  const int M = static_cast<int>(db.models.size()), V = static_cast<int>(db.views.size());
  if (M == 0 || V == 0 || db.descriptors.rows != M * V)
    throw std::invalid_argument("the model database has no descriptors for its " + std::to_string(M) + " models");
  const Whitening wh = fit_whitening(db.descriptors, o);
  const cv::Mat D = wh.apply(db.descriptors);
  const Grid grid(db.views);
  const Eigen::Vector3d up = scene_up(scene);
  std::map<std::string, int> cam_of;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) cam_of[scene.cameras[i].name] = static_cast<int>(i);
  Eigen::Vector3d e1, e2;
  ground_basis(up, e1, e2);
  out.info = {{"up", {up.x(), up.y(), up.z()}},
              {"e1", {e1.x(), e1.y(), e1.z()}},
              {"e2", {e2.x(), e2.y(), e2.z()}},
              {"whiten", o.whiten},
              {"constrain_azimuth", o.constrain_azimuth}};
  for (const auto& obj : det.objects) {
    std::vector<ViewQuery> q;
    // Boxes cut by the border show part of the car, squeezed into the
    // descriptor's square: used only when the object has no whole box.
    bool whole = false;
    for (const auto& v : det.views)
      for (const auto& b : v.boxes)
        whole = whole || (b.object == obj.id && !b.truncated && (!b.inferred || o.use_inferred));
    for (std::size_t v = 0; v < det.views.size(); ++v) {
      const auto cam = cam_of.find(det.views[v].view);
      if (cam == cam_of.end()) continue;
      for (const auto& b : det.views[v].boxes) {
        if (b.object != obj.id || (b.inferred && !o.use_inferred) || (whole && b.truncated)) continue;
        const cv::Mat& img = images.at(static_cast<std::size_t>(cam->second));
        const auto d = cad_database::shape_descriptor(img, {b.box.x0, b.box.y0, b.box.width(), b.box.height()});
        const cv::Mat qd = wh.apply(cv::Mat(1, static_cast<int>(d.size()), CV_32F, const_cast<float*>(d.data())));
        ViewQuery vq;
        vq.det_view = static_cast<int>(v);
        vq.camera = cam->second;
        vq.bearing = bearing(scene.cameras[static_cast<std::size_t>(cam->second)], obj.centre, up);
        vq.levels = grid.levels_near(vq.bearing.elevation_deg);
        // Against every render at once, without transposing the database.
        cv::gemm(qd, D, 1.0, cv::noArray(), 0.0, vq.similarity, cv::GEMM_2_T);
        q.push_back(std::move(vq));
      }
    }
    data::ObjectPose pose;
    pose.object = obj.id;
    if (q.empty()) {
      pose.extra["note"] = "no box of this object to describe";
      out.objects.push_back(pose);
      continue;
    }
    // Score of model m under heading yaw for one view, and its viewpoint.
    const auto view_score = [&](const ViewQuery& vq, int m, double yaw, int* best_view) {
      const float* s = vq.similarity.ptr<float>(0) + static_cast<std::size_t>(m) * V;
      double best = -1e30;
      for (int l : vq.levels) {
        int v0, v1;
        double w;
        grid.bracket(l, vq.bearing.azimuth_deg - yaw, v0, v1, w);
        const double sc = (1 - w) * s[v0] + w * s[v1];
        if (sc > best) {
          best = sc;
          if (best_view) *best_view = w < 0.5 ? v0 : v1;
        }
      }
      return best;
    };
    struct Ranked {
      int model;
      double score, yaw;
    };
    std::vector<Ranked> ranked;
    for (int m = 0; m < M; ++m) {
      Ranked r{m, -1e30, 0};
      if (o.constrain_azimuth) {
        for (int k = 0; k < std::max(1, o.yaw_steps); ++k) {
          const double yaw = 360.0 * k / std::max(1, o.yaw_steps);
          double s = 0;
          for (const auto& vq : q) s += view_score(vq, m, yaw, nullptr);
          if (s > r.score) r.score = s, r.yaw = yaw;
        }
      } else {
        double s = 0;
        for (const auto& vq : q) {
          const float* row = vq.similarity.ptr<float>(0) + static_cast<std::size_t>(m) * V;
          s += *std::max_element(row, row + V);
        }
        r.score = s;
      }
      r.score /= static_cast<double>(q.size());
      ranked.push_back(r);
    }
    std::stable_sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) { return a.score > b.score; });
    json yaws = json::array();
    for (int k = 0; k < std::min<int>(o.top, M); ++k) {
      const Ranked& r = ranked[static_cast<std::size_t>(k)];
      pose.ranked.push_back({r.model, db.models[static_cast<std::size_t>(r.model)].name, r.score});
      yaws.push_back(r.yaw);
    }
    const Ranked& best = ranked.front();
    for (const auto& vq : q) {
      int vp = 0;
      double sc = 0;
      if (o.constrain_azimuth) {
        sc = view_score(vq, best.model, best.yaw, &vp);
      } else {
        const float* row = vq.similarity.ptr<float>(0) + static_cast<std::size_t>(best.model) * V;
        vp = static_cast<int>(std::max_element(row, row + V) - row);
        sc = row[vp];
      }
      const auto& view = db.views[static_cast<std::size_t>(vp)];
      pose.views.push_back(
          {det.views[static_cast<std::size_t>(vq.det_view)].view, vp, view.azimuth_deg, view.elevation_deg, sc});
    }
    pose.model = best.model;
    pose.name = db.models[static_cast<std::size_t>(best.model)].name;
    pose.extra = {{"yaw_deg", best.yaw}, {"ranked_yaw_deg", yaws}, {"views_described", q.size()}};
    out.objects.push_back(pose);
  }
  return out;
}

}  // namespace ibrflow::cad_retrieve
