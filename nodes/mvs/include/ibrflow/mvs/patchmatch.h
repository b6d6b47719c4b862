// PatchMatch multi-view stereo on the CPU (Bleyer et al. 2011's slanted
// support windows; Galliani et al. 2015, Gipuma: red-black propagation;
// Schönberger et al. 2016, COLMAP: bilateral NCC, geometric consistency).
// Every pixel of a reference view holds a plane hypothesis (depth along
// the camera z and a normal facing the camera); the plane induces a
// homography into each source view, and the hypothesis costs 1 - NCC of the
// bilateral-weighted window there, averaged over the best sources. Random
// planes are spread by checkerboard propagation (half the pixels update
// from their other-colour neighbours, race-free in parallel) and refined by
// shrinking random perturbations. A second pass adds the forward-backward
// reprojection error through the sources' own depth maps (geometric
// consistency), so occlusions and textureless areas stop agreeing by chance.
#pragma once

#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace ibrflow::mvs {

struct PatchMatchOptions {
  int window_radius = 5;          // px of the views as given (already scaled)
  int window_step = 2;            // every other pixel of the window (COLMAP's default)
  double sigma_colour = 0.2;      // bilateral weight of the grey difference (grey in [0, 1])
  double sigma_spatial = 5.0;     // and of the distance, px
  int iterations = 5;             // red-black sweeps (each: propagation + refinement)
  int perturbations = 2;          // refinement candidates per pixel and sweep
  double cost_max = 1.2;          // a source's 1 - NCC is clamped here (occlusion, no overlap)
  int best_sources = 0;           // sources averaged per hypothesis; 0: half of them, at least 1
  double geometric_weight = 0.3;  // per px of forward-backward error, added to a source's cost
  double geometric_max_px = 3.0;  // that error is clamped here
  double min_variance = 1e-4;     // a window flatter than this (grey variance) has no NCC
  std::uint32_t seed = 1;
};

// One view: grey in [0, 1] (CV_32F) and its camera, at the scale the views
// are matched at (data::Camera of that size).
struct StereoView {
  cv::Mat grey;
  data::Camera camera;
};

struct DepthNormal {
  cv::Mat depth;   // CV_32F camera z; 0 where there is no hypothesis
  cv::Mat normal;  // CV_32FC3 camera frame, unit, facing the camera
  cv::Mat cost;    // CV_32F aggregated cost in [0, cost_max]
};

// The reference view's plane per pixel. Depths are drawn in [dmin, dmax]
// (uniform in inverse depth). `previous` (optional) starts from an earlier
// pass instead of random planes; `source_maps` (optional, one per source,
// entries may be null) adds the geometric term. `on_sweep` runs before each
// sweep (a cancellation check may throw). Throws std::invalid_argument for
// empty or mismatched images, no sources or a bad depth range.
DepthNormal patchmatch(const StereoView& ref, const std::vector<StereoView>& sources, double dmin, double dmax,
                       const PatchMatchOptions& o, const DepthNormal* previous = nullptr,
                       const std::vector<const DepthNormal*>& source_maps = {},
                       const std::function<void()>& on_sweep = {});

// The cost of one plane at one pixel (for tests and diagnostics): depth `d`
// along the camera z, normal `n` (camera frame).
double plane_cost(const StereoView& ref, const std::vector<StereoView>& sources, int x, int y, double d,
                  const Eigen::Vector3d& n, const PatchMatchOptions& o);

// Up to k source views for view `ref`: by the sparse points both see, each
// weighted by min(1, angle / 5 deg) of its triangulation angle (points
// under min_angle_deg count nothing), best first; without shared points,
// the nearest cameras that face the same way. Never `ref` itself.
std::vector<int> choose_sources(const data::Scene& scene, int ref, int k, double min_angle_deg = 1.0);

// The depth range of view `ref` from the sparse points it sees (1st and
// 99th percentile of their depths, widened by `margin`); nullopt-like
// {0, 0} when it sees fewer than 10.
std::pair<double, double> depth_range(const data::Scene& scene, int ref, double margin = 0.25);

}  // namespace ibrflow::mvs
