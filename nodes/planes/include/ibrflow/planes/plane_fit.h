// A plane per superpixel (thesis §3.3.2): the superpixel's depth samples,
// unprojected to the view's camera space, are filtered by a sphere around
// their weighted geometric median (Eq. 3.5), a plane is found by RANSAC with
// the weighted Gaussian score (Eq. 3.6) and refitted to its inliers by
// weighted SVD; it is kept only when it is stable (a clear smallest singular
// value) and not seen at a grazing angle (§3.3.2.3). The fronto-parallel
// plane at the median depth (FPLAN, §3.3.1) is there whenever any sample is.
//
// Plane convention (superpixels.h): n.X + d = 0 in camera coordinates, n unit
// and oriented away from the camera (n . ray > 0), so d < 0 for a plane in
// front. Rows without a valid RANSAC plane hold the fronto-parallel plane
// n = (0, 0, 1), d = -median_depth.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace ibrflow::planes {

struct PlaneParams {
  // Sphere radius as a multiple of the superpixel's own extent at the
  // median's depth (the thesis' radius, factor 1: the distance from the
  // median to its farthest pixel unprojected at the median's depth). A
  // plane tilted by θ from fronto-parallel keeps all its samples when the
  // factor is ≥ 1/cos θ; 2 keeps planes up to 60° whole. 0 disables the filter.
  double sphere_radius_factor = 2.0;
  int ransac_iterations = 200;  // minimal sets tried; all of them when fewer exist
  // τ of Eq. 3.6 (also the inlier distance) as a fraction of the median
  // depth, since MVS noise grows with depth. Floored at 1e-12 of the depth.
  double sigma = 0.003;
  // A plane needs its thickness clearly below its narrower extent: rejected
  // when s3 / s2 (smallest over middle singular value) exceeds this.
  double max_singular_ratio = 0.3;
  // Rejected when the normal and the viewing ray through the superpixel's
  // centroid are further apart than this.
  double max_grazing_deg = 80.0;
  std::uint64_t seed = 1;
};

// Where a superpixel lies in its image; what the sphere filter needs.
struct Footprint {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // px
  // Distance from the centroid to the nearest contour pixel: the standard
  // deviation of the Gaussian weights of Eq. 3.5, which discourage samples
  // near the boundary (they often lie on the other side of a depth edge).
  double contour_distance = 1;
  // Convex hull of its pixel centres: its farthest pixel from any point is
  // one of these.
  std::vector<Eigen::Vector2d> hull;
};

struct Intrinsics {
  double fx = 1, fy = 1, cx = 0, cy = 0;
  static Intrinsics of(const data::Camera& c) { return {c.fx, c.fy, c.cx, c.cy}; }
  Eigen::Vector3d unproject(const Eigen::Vector2d& px, double depth) const {
    return {(px.x() - cx) / fx * depth, (px.y() - cy) / fy * depth, depth};
  }
  Eigen::Vector3d ray(const Eigen::Vector2d& px) const {
    return Eigen::Vector3d((px.x() - cx) / fx, (px.y() - cy) / fy, 1.0).normalized();
  }
};

enum class Reject {
  None,
  NoSamples,       // nothing usable: no plane, no fronto-parallel depth
  TooFewSamples,   // < 3 usable samples
  TooFewFiltered,  // < 3 left inside the sphere
  Degenerate,      // every minimal set or the inliers are collinear
  Unstable,        // s3 / s2 > max_singular_ratio
  Grazing,         // normal too far from the viewing ray
  BehindCamera,    // the centroid's ray meets the plane behind the camera
};
std::string_view to_string(Reject r);

struct PlaneFit {
  data::SuperpixelPlane plane;
  Reject reject = Reject::NoSamples;
  int usable = 0;    // samples with finite position, depth > 0, weight > 0
  int filtered = 0;  // of those, inside the sphere
  double grazing_deg = 0;
};

// Weighted geometric median (Eq. 3.5) by Weiszfeld iterations; a distance
// under 1e-12 of the points' spread is clamped so an iterate landing on a
// sample does not divide by zero. Weights ≤ 0 are ignored; an empty or
// weightless set gives the origin.
Eigen::Vector3d weighted_geometric_median(std::span<const Eigen::Vector3d> points, std::span<const double> weights);

// Indices of the points inside the sphere of Eq. 3.5 around their weighted
// geometric median, with weights w_i · N(|x_i − centroid|; contour_distance).
// The thesis writes Eq. 3.5 over the 2-D projections but centres its sphere
// on a 3-D sample; the median is taken in 3-D here, which is what lets a
// superpixel split by a depth edge keep its majority depth (a 2-D median
// cannot tell the two depths apart).
std::vector<int> sphere_filter(std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector2d> pixels,
                               std::span<const double> weights, const Footprint& fp, const Intrinsics& K,
                               double radius_factor);

// Angle in degrees between a plane normal and a viewing ray, in [0, 90].
double grazing_angle_deg(const Eigen::Vector3d& normal, const Eigen::Vector3d& ray);

// One superpixel's samples (any flags; unusable ones are skipped).
PlaneFit fit_plane(std::span<const data::DepthSample> samples, const Footprint& fp, const Intrinsics& K,
                   const PlaneParams& p, std::uint64_t seed);

struct PlaneStats {
  int superpixels = 0;
  int valid = 0;                                      // kPlaneValid
  int fronto_only = 0;                                // kFrontoValid without a plane
  int none = 0;                                       // no sample at all
  std::vector<int> rejects = std::vector<int>(8, 0);  // by Reject
  void add(const PlaneStats& o);
};

// Footprints of every superpixel of a view: from the label image when there
// is one (exact contour and hull), else from the bounding boxes.
std::vector<Footprint> footprints(const data::SuperpixelView& view);

// Every superpixel of one view; planes indexed by superpixel id.
data::PlaneView estimate_planes(const data::SuperpixelView& view, const data::DepthSampleView& samples,
                                const data::Camera& cam, const PlaneParams& p, PlaneStats* stats = nullptr);

}  // namespace ibrflow::planes
