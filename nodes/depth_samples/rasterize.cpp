// A CPU z-buffer for mesh depth maps: no GL context needed in preprocessing
// or on a headless machine, and the depth is exact for planar triangles.
#include "ibrflow/depth_samples/depth_samples.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace ibrflow::depth_samples {
namespace {

struct ScreenTri {
  std::array<Eigen::Vector2d, 3> p;  // pixel coordinates
  std::array<double, 3> inv_z;
  int y0 = 0, y1 = -1;  // pixel rows whose centres may be covered
};

constexpr int kBand = 16;  // rows per parallel band

// Clips a camera-space triangle against z >= near (Sutherland-Hodgman with
// one plane): 0, 3 or 4 vertices.
int clip_near(const std::array<Eigen::Vector3d, 3>& in, double near, std::array<Eigen::Vector3d, 4>& out) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = in[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& b = in[static_cast<std::size_t>((i + 1) % 3)];
    const bool ina = a.z() >= near, inb = b.z() >= near;
    if (ina) out[static_cast<std::size_t>(n++)] = a;
    if (ina != inb) {
      const double t = (near - a.z()) / (b.z() - a.z());  // b.z != a.z: one side is in, one out
      out[static_cast<std::size_t>(n++)] = a + t * (b - a);
    }
  }
  return n;
}

bool make_screen_tri(const data::Camera& cam, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, ScreenTri& t) {
  const std::array<const Eigen::Vector3d*, 3> v{&a, &b, &c};
  double ymin = INFINITY, ymax = -INFINITY;
  for (std::size_t i = 0; i < 3; ++i) {
    t.p[i] = cam.project_camera(*v[i]);
    t.inv_z[i] = 1.0 / v[i]->z();
    ymin = std::min(ymin, t.p[i].y());
    ymax = std::max(ymax, t.p[i].y());
  }
  const Eigen::Vector2d e1 = t.p[1] - t.p[0], e2 = t.p[2] - t.p[0];
  const double area = e1.x() * e2.y() - e1.y() * e2.x();
  if (!std::isfinite(area) || std::abs(area) < 1e-12) return false;
  // Row r's centre is r + 0.5.
  t.y0 = static_cast<int>(std::max(0.0, std::ceil(ymin - 0.5)));
  t.y1 = static_cast<int>(std::min(static_cast<double>(cam.height - 1), std::floor(ymax - 0.5)));
  return t.y0 <= t.y1;
}

void raster_rows(const ScreenTri& t, int r0, int r1, cv::Mat& depth) {
  const Eigen::Vector2d &p0 = t.p[0], &p1 = t.p[1], &p2 = t.p[2];
  const double area = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
  const double inv_area = 1.0 / area;  // make_screen_tri refused |area| ~ 0
  const double xmin = std::min({p0.x(), p1.x(), p2.x()}), xmax = std::max({p0.x(), p1.x(), p2.x()});
  const int x0 = static_cast<int>(std::max(0.0, std::ceil(xmin - 0.5)));
  const int x1 = static_cast<int>(std::min(static_cast<double>(depth.cols - 1), std::floor(xmax - 0.5)));
  constexpr double kEdgeEps = -1e-12;  // inclusive edges: shared edges may be drawn twice, never missed
  auto edge = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double x, double y) {
    return (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x());
  };
  for (int r = std::max(r0, t.y0); r <= std::min(r1, t.y1); ++r) {
    double* row = depth.ptr<double>(r);
    const double y = r + 0.5;
    for (int c = x0; c <= x1; ++c) {
      const double x = c + 0.5;
      const double w0 = edge(p1, p2, x, y) * inv_area;
      const double w1 = edge(p2, p0, x, y) * inv_area;
      const double w2 = edge(p0, p1, x, y) * inv_area;
      if (w0 < kEdgeEps || w1 < kEdgeEps || w2 < kEdgeEps) continue;
      const double iz = w0 * t.inv_z[0] + w1 * t.inv_z[1] + w2 * t.inv_z[2];
      if (!(iz > 0)) continue;
      const double z = 1.0 / iz;
      if (row[c] == 0 || z < row[c]) row[c] = z;
    }
  }
}

}  // namespace

cv::Mat rasterize_depth(const data::TriMesh& mesh, const data::Camera& cam, double near) {
  cv::Mat depth(std::max(0, cam.height), std::max(0, cam.width), CV_64F, cv::Scalar(0));
  if (depth.empty() || mesh.faces.empty()) return depth;
  near = std::max(near, 1e-12);
  const int nv = static_cast<int>(mesh.vertices.size());
  // Clipping splits a triangle into at most two.
  std::vector<std::array<ScreenTri, 2>> slots(mesh.faces.size());
  std::vector<std::uint8_t> used(mesh.faces.size(), 0);
  tbb::parallel_for(std::size_t{0}, mesh.faces.size(), [&](std::size_t f) {
    const Eigen::Vector3i& F = mesh.faces[f];
    std::array<Eigen::Vector3d, 3> v;
    for (int k = 0; k < 3; ++k) {
      if (F[k] < 0 || F[k] >= nv) return;  // a bad index draws nothing
      v[static_cast<std::size_t>(k)] = cam.to_camera(mesh.vertices[static_cast<std::size_t>(F[k])]);
    }
    std::array<Eigen::Vector3d, 4> c;
    const int n = clip_near(v, near, c);
    if (n >= 3 && make_screen_tri(cam, c[0], c[1], c[2], slots[f][0])) used[f] |= 1;
    if (n == 4 && make_screen_tri(cam, c[0], c[2], c[3], slots[f][1])) used[f] |= 2;
  });
  const int bands = (depth.rows + kBand - 1) / kBand;
  std::vector<std::vector<const ScreenTri*>> bins(static_cast<std::size_t>(bands));
  for (std::size_t f = 0; f < slots.size(); ++f)
    for (int k = 0; k < 2; ++k) {
      if (!(used[f] & (1 << k))) continue;
      const ScreenTri& t = slots[f][static_cast<std::size_t>(k)];
      for (int b = t.y0 / kBand; b <= t.y1 / kBand; ++b) bins[static_cast<std::size_t>(b)].push_back(&t);
    }
  tbb::parallel_for(0, bands, [&](int b) {
    const int r0 = b * kBand, r1 = std::min(depth.rows, r0 + kBand) - 1;
    for (const ScreenTri* t : bins[static_cast<std::size_t>(b)]) raster_rows(*t, r0, r1, depth);
  });
  return depth;
}

}  // namespace ibrflow::depth_samples
