// Depth-map fusion (as COLMAP's StereoFusion, Schönberger et al. 2016 §4.6,
// simplified): a pixel's point is kept when other views' depth maps agree
// with it (depth within a tolerance, its back-projection reprojecting
// within a few pixels, normals within an angle); the agreeing pixels are
// consumed, so each surface point is emitted once, averaged over its views,
// with those views as its track, as the sparse points are.
#pragma once

#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ibrflow::mvs {

struct FuseOptions {
  double max_cost = 0.5;          // pixels costlier than this (1 - NCC, ibr.mvs.patchmatch) take no part
  int min_views = 2;              // views a point must be consistent in, its own included
  double depth_tolerance = 0.01;  // relative depth difference allowed
  double reprojection_px = 2.0;   // at the maps' scale
  double normal_deg = 20;         // largest angle between the views' normals
  int step = 1;                   // every step-th pixel (each axis) of a view starts a point
};

// One view's map at its matching scale; `camera` is of that size, in the
// scene's frame, and `view` its index in the scene.
struct MapView {
  int view = 0;
  data::Camera camera;
  cv::Mat depth;   // CV_32F, 0 = none
  cv::Mat normal;  // CV_32FC3 world frame (empty: no normal test)
  cv::Mat cost;    // CV_32F (empty: every pixel takes part)
};

struct FuseStats {
  std::vector<long> started, kept;  // per map: candidate pixels and points it emitted
  double mean_track = 0;
};

// Points with tracks in the scene's cameras (`cameras`, full size; pixel
// coordinates as the sparse points'), coloured from `images` (BGR, camera
// order; may be empty: grey). Throws std::invalid_argument for maps whose
// sizes disagree with their cameras or a view index outside `cameras`.
std::vector<data::ScenePoint> fuse(const std::vector<MapView>& maps, const std::vector<data::Camera>& cameras,
                                   const std::vector<cv::Mat>& images, const FuseOptions& o,
                                   FuseStats* stats = nullptr);

// Binary little-endian PLY of the points: x y z (double), red green blue.
void write_points_ply(const std::string& file, const std::vector<data::ScenePoint>& points);

}  // namespace ibrflow::mvs
