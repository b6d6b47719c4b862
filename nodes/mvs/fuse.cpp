#include "ibrflow/mvs/fuse.h"

#include <Eigen/LU>

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace ibrflow::mvs {
namespace {

using Vec3 = Eigen::Vector3d;

// The pixel of X in camera c (integer index; pixel i covers [i, i+1)).
bool pixel_of(const data::Camera& c, const Vec3& X, int& x, int& y, double& z) {
  const Vec3 xc = c.to_camera(X);
  z = xc.z();
  if (!(z > 0)) return false;
  const Eigen::Vector2d p = c.project_camera(xc);
  x = static_cast<int>(std::floor(p.x()));
  y = static_cast<int>(std::floor(p.y()));
  return x >= 0 && y >= 0 && x < c.width && y < c.height;
}

// `Kinv` is c.K().inverse(), made once per map: this runs per pixel and view pair.
Vec3 back_project(const data::Camera& c, const Eigen::Matrix3d& Kinv, int x, int y, double d) {
  return c.R.transpose() * (d * (Kinv * Vec3(x + 0.5, y + 0.5, 1.0)) - c.t);
}

Vec3 normal_at(const cv::Mat& n, int x, int y) {
  const cv::Vec3f& v = n.at<cv::Vec3f>(y, x);
  return {v[0], v[1], v[2]};
}

}  // namespace

std::vector<data::ScenePoint> fuse(const std::vector<MapView>& maps, const std::vector<data::Camera>& cameras,
                                   const std::vector<cv::Mat>& images, const FuseOptions& o, FuseStats* stats) {
  for (const auto& m : maps) {
    if (m.view < 0 || m.view >= static_cast<int>(cameras.size()))
      throw std::invalid_argument("fuse: map of view " + std::to_string(m.view) + " has no camera");
    const cv::Size s(m.camera.width, m.camera.height);
    if (m.depth.type() != CV_32F || m.depth.size() != s || (!m.normal.empty() && m.normal.size() != s) ||
        (!m.cost.empty() && m.cost.size() != s))
      throw std::invalid_argument("fuse: the maps of view '" + m.camera.name + "' are not its camera's size");
  }
  const double cos_normal = std::cos(o.normal_deg * M_PI / 180);
  const int step = std::max(1, o.step);
  std::vector<cv::Mat> used;
  for (const auto& m : maps) used.emplace_back(m.depth.size(), CV_8U, cv::Scalar(0));
  const auto usable = [&](std::size_t k, int x, int y) {
    const MapView& m = maps[k];
    return !used[k].at<std::uint8_t>(y, x) && m.depth.at<float>(y, x) > 0 &&
           (m.cost.empty() || m.cost.at<float>(y, x) <= o.max_cost);
  };
  FuseStats st;
  st.started.assign(maps.size(), 0);
  st.kept.assign(maps.size(), 0);
  std::vector<data::ScenePoint> out;
  double track_sum = 0;
  struct Hit {
    std::size_t map;
    int x, y;
  };
  std::vector<Hit> hits;
  std::vector<Eigen::Matrix3d> Kinv;
  for (const auto& m : maps) Kinv.push_back(m.camera.K().inverse());
  for (std::size_t i = 0; i < maps.size(); ++i) {
    const MapView& mi = maps[i];
    for (int y = 0; y < mi.depth.rows; y += step)
      for (int x = 0; x < mi.depth.cols; x += step) {
        if (!usable(i, x, y)) continue;
        ++st.started[i];
        const Vec3 X = back_project(mi.camera, Kinv[i], x, y, mi.depth.at<float>(y, x));
        const bool with_normal = !mi.normal.empty();
        const Vec3 ni = with_normal ? normal_at(mi.normal, x, y) : Vec3::Zero();
        hits.assign(1, {i, x, y});
        Vec3 sum = X;
        for (std::size_t j = 0; j < maps.size(); ++j) {
          if (j == i) continue;
          const MapView& mj = maps[j];
          int qx = 0, qy = 0;
          double z = 0;
          if (!pixel_of(mj.camera, X, qx, qy, z) || !usable(j, qx, qy)) continue;
          const double dj = mj.depth.at<float>(qy, qx);
          if (std::abs(z - dj) > o.depth_tolerance * dj) continue;
          const Vec3 Xj = back_project(mj.camera, Kinv[j], qx, qy, dj);
          const Eigen::Vector2d back = mi.camera.project_camera(mi.camera.to_camera(Xj));
          if ((back - Eigen::Vector2d(x + 0.5, y + 0.5)).norm() > o.reprojection_px) continue;
          if (with_normal && !mj.normal.empty() && normal_at(mj.normal, qx, qy).dot(ni) < cos_normal) continue;
          hits.push_back({j, qx, qy});
          sum += Xj;
        }
        if (static_cast<int>(hits.size()) < o.min_views) continue;
        data::ScenePoint p;
        p.X = sum / static_cast<double>(hits.size());
        for (const Hit& h : hits) {
          used[h.map].at<std::uint8_t>(h.y, h.x) = 1;
          const data::Camera& full = cameras[static_cast<std::size_t>(maps[h.map].view)];
          Eigen::Vector2d px;
          if (!full.project(p.X, px)) continue;
          p.track.push_back({maps[h.map].view, px});
        }
        const data::Camera& own = cameras[static_cast<std::size_t>(mi.view)];
        Eigen::Vector2d px;
        const auto view = static_cast<std::size_t>(mi.view);
        if (view < images.size() && !images[view].empty() && own.project(p.X, px)) {
          const int ix = std::clamp(static_cast<int>(px.x()), 0, images[view].cols - 1);
          const int iy = std::clamp(static_cast<int>(px.y()), 0, images[view].rows - 1);
          const cv::Vec3b& c = images[view].at<cv::Vec3b>(iy, ix);
          p.rgb = {c[2], c[1], c[0]};
        }
        track_sum += static_cast<double>(p.track.size());
        ++st.kept[i];
        out.push_back(std::move(p));
      }
  }
  st.mean_track = out.empty() ? 0 : track_sum / static_cast<double>(out.size());
  if (stats) *stats = st;
  return out;
}

void write_points_ply(const std::string& file, const std::vector<data::ScenePoint>& points) {
  std::ofstream f(file, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write " + file);
  f << "ply\nformat binary_little_endian 1.0\nelement vertex " << points.size()
    << "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\n"
       "property uchar blue\nend_header\n";
  for (const auto& p : points) {
    f.write(reinterpret_cast<const char*>(p.X.data()), 3 * sizeof(double));
    f.write(reinterpret_cast<const char*>(p.rgb.data()), 3);
  }
  if (!f) throw std::runtime_error("cannot write " + file);
}

}  // namespace ibrflow::mvs
