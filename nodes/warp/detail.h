// Geometry helpers shared by the warp sources (not part of the API).
#pragma once

#include "ibrflow/warp/superpixel_warp.h"

#include <optional>

namespace ibrflow::warp::detail {

// A plane whose distance from the source centre is below this fraction of
// the scene scale passes through the centre: it projects to a line and its
// homography divides by ~0.
inline constexpr double kMinPlaneDistance = 1e-9;
// Rays closer to parallel than this (cosine to the plane normal) miss it.
inline constexpr double kMinRayPlaneCosine = 1e-9;
// A PLAN plane seen more obliquely than this through its box centre is not
// rendered: the intersection depth there is too ill-conditioned to trust.
inline constexpr double kMaxIncidenceDeg = 88.0;
// Points with z at or below this fraction of their distance are behind (or
// on the plane of) the target camera.
inline constexpr double kMinTargetDepth = 1e-9;

struct Plane {
  Eigen::Vector3d n;  // unit
  double d = 0;
};

double plane_distance_floor(const RelativePose& pose, double scene_scale);
// Normalised plane, or nullopt when n is degenerate or |d| <= floor.
std::optional<Plane> usable_plane(const Eigen::Vector3d& n, double d, double floor);
// K^-1 (x, y, 1): the camera-space ray with z = 1.
Eigen::Vector3d pixel_ray(const data::Camera& c, const Eigen::Vector2d& px);
// Source depth where the ray (z = 1) meets the plane; nullopt when parallel
// or behind the source camera.
std::optional<double> ray_plane_depth(const Eigen::Vector3d& ray, const Plane& p);
bool in_front(const Eigen::Vector3d& xt);

// The grown box of a superpixel in continuous source pixels: the bbox of
// pixel indices covers [x, x + w] x [y, y + h], grown by expand_px per side.
inline cv::Rect2d grown_box(const cv::Rect& bbox, double expand_px) {
  return {bbox.x - expand_px, bbox.y - expand_px, bbox.width + 2 * expand_px, bbox.height + 2 * expand_px};
}

// Cell and barycentrics of a point in a g x g grid over `box`: vertex ids of
// its triangle (i, i+1, i+g) or (i+1, i+g+1, i+g) and weights summing to 1.
struct GridLocation {
  std::array<int, 3> v{};
  Eigen::Vector3d beta = Eigen::Vector3d::Zero();
};
// Points outside the box (beyond a rounding tolerance) give nullopt unless
// `clamp`, which moves them onto the border first.
std::optional<GridLocation> locate_in_grid(const cv::Rect2d& box, int g, Eigen::Vector2d p, bool clamp);

}  // namespace ibrflow::warp::detail
