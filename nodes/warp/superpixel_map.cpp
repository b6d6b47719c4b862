// One superpixel mapped into a target camera: planes by ray intersection,
// SWARP by the solved mesh; and the patch the renderers draw.
#include "detail.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ibrflow::warp {

namespace {

// Corners that meet the plane this much farther than the box centre are
// nearly parallel to it; their depth is not trusted for the quad.
constexpr double kMaxCornerDepthRatio = 100.0;

std::array<float, 3> to_float(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

std::optional<detail::Plane> method_plane(const SuperpixelGeometry& g, Method method, double floor) {
  const data::SuperpixelPlane& p = g.plane;
  if (method == Method::FPLAN) {
    if (!(p.flags & data::kFrontoValid) || !std::isfinite(p.median_depth) || !(p.median_depth > 0)) return std::nullopt;
    return detail::usable_plane(Eigen::Vector3d(0, 0, 1), -p.median_depth, floor);
  }
  if (!(p.flags & data::kPlaneValid)) return std::nullopt;
  return detail::usable_plane(p.n, p.d, floor);
}

// Source depth of the plane through the box centre, when it is seen at a
// usable angle there.
std::optional<double> centre_depth(const data::Camera& source, const cv::Rect2d& box, const detail::Plane& plane) {
  const Eigen::Vector3d ray = detail::pixel_ray(source, {box.x + 0.5 * box.width, box.y + 0.5 * box.height});
  const double max_cos = std::cos(detail::kMaxIncidenceDeg * std::numbers::pi / 180.0);
  if (!(std::abs(plane.n.dot(ray)) >= max_cos * ray.norm())) return std::nullopt;
  return detail::ray_plane_depth(ray, plane);
}

}  // namespace

SuperpixelMap map_superpixel(const SourceView& view, int superpixel, Method method, const data::Camera& target,
                             const SwarpSystem* swarp) {
  return map_superpixel(view, superpixel, method, target, swarp, WarpOptions{}.expand_px);
}

SuperpixelMap map_superpixel(const SourceView& view, int superpixel, Method method, const data::Camera& target,
                             const SwarpSystem* swarp, double expand_px) {
  if (superpixel < 0 || superpixel >= static_cast<int>(view.superpixels.size()))
    throw std::invalid_argument("map_superpixel: superpixel " + std::to_string(superpixel) + " is outside 0.." +
                                std::to_string(view.superpixels.size() - 1) + " of view '" + view.camera.name + "'");
  if (!(expand_px >= 0) || !std::isfinite(expand_px))
    throw std::invalid_argument("map_superpixel: expand_px = " + std::to_string(expand_px) +
                                ", must be finite and >= 0");
  const SuperpixelGeometry& g = view.superpixels[static_cast<std::size_t>(superpixel)];
  SuperpixelMap m;
  m.superpixel_ = superpixel;
  m.method_ = method;
  m.source_ = &view.camera;
  m.pose_ = relative_pose(view.camera, target);
  m.target_ = target;

  if (method == Method::SWARP) {
    if (!swarp)
      throw std::invalid_argument("map_superpixel: SWARP for superpixel " + std::to_string(superpixel) +
                                  " needs its SwarpSystem");
    m.grid_ = swarp->grid();
    m.box_ = swarp->box();
    m.rest_ = swarp->rest();
    m.valid_ = swarp->valid() && swarp->solve(view.camera, target, m.warped_, m.depth_, m.inverse_depth_);
    return m;
  }
  m.grid_ = 2;
  m.box_ = detail::grown_box(g.bbox, expand_px);
  const auto plane = method_plane(g, method, detail::plane_distance_floor(m.pose_, g.plane.median_depth));
  if (!plane) return m;
  const auto depth = centre_depth(view.camera, m.box_, *plane);
  if (!depth) return m;
  m.n_ = plane->n;
  m.d_ = plane->d;
  m.centre_depth_ = *depth;
  m.valid_ = true;
  return m;
}

std::optional<Eigen::Vector3d> SuperpixelMap::map(const Eigen::Vector2d& source_px) const {
  if (!valid_ || !source_px.allFinite()) return std::nullopt;
  if (method_ == Method::SWARP) {
    const auto loc = detail::locate_in_grid(box_, grid_, source_px, false);
    if (!loc) return std::nullopt;
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    for (std::size_t a = 0; a < 3; ++a)
      p += loc->beta[static_cast<Eigen::Index>(a)] * warped_[static_cast<std::size_t>(loc->v[a])];
    return Eigen::Vector3d(p.x(), p.y(), depth_at(p));
  }
  const Eigen::Vector3d ray = detail::pixel_ray(*source_, source_px);
  const auto lambda = detail::ray_plane_depth(ray, {n_, d_});
  if (!lambda) return std::nullopt;
  const Eigen::Vector3d xt = pose_.R * (*lambda * ray) + pose_.t;
  if (!detail::in_front(xt)) return std::nullopt;
  const Eigen::Vector2d px = target_.project_camera(xt);
  if (!px.allFinite()) return std::nullopt;
  return Eigen::Vector3d(px.x(), px.y(), xt.z());
}

double SuperpixelMap::depth_at(const Eigen::Vector2d& px) const {
  const double inv = inverse_depth_.dot(Eigen::Vector3d(px.x(), px.y(), 1.0));
  // solve() checked the fit on the mesh; points beyond it are clamped the same way.
  return std::clamp(std::isfinite(inv) && inv > 0 ? 1.0 / inv : depth_, 0.5 * depth_, 2.0 * depth_);
}

Patch SuperpixelMap::patch() const {
  Patch p;
  p.superpixel = superpixel_;
  p.method = method_;
  p.grid = grid_;
  if (!valid_) return p;
  if (method_ == Method::SWARP) {
    p.vertices.resize(rest_.size());
    for (std::size_t k = 0; k < rest_.size(); ++k) {
      p.vertices[k].target = to_float(depth_at(warped_[k]) * detail::pixel_ray(target_, warped_[k]));
      p.vertices[k].source = to_float(Eigen::Vector3d(rest_[k].x(), rest_[k].y(), 1.0));
    }
    return p;
  }
  const detail::Plane plane{n_, d_};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const Eigen::Vector2d corner(box_.x + j * box_.width, box_.y + i * box_.height);
      const Eigen::Vector3d ray = detail::pixel_ray(*source_, corner);
      auto h = detail::ray_plane_depth(ray, plane);
      if (!h || *h > kMaxCornerDepthRatio * centre_depth_) h = centre_depth_;
      PatchVertex v;
      v.target = to_float(pose_.R * (*h * ray) + pose_.t);
      v.source = to_float(Eigen::Vector3d(corner.x() * *h, corner.y() * *h, *h));
      p.vertices.push_back(v);
    }
  return p;
}

std::vector<SwarpSystem> prepare_swarp(const SourceView& view, const WarpOptions& o, Solver solver) {
  std::vector<SwarpSystem> systems(view.superpixels.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, systems.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i)
      systems[i] = SwarpSystem(view.superpixels[i], view.camera, o, solver);
  });
  return systems;
}

}  // namespace ibrflow::warp
