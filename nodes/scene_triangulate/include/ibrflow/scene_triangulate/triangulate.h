// Sparse points for cameras whose poses are known (NeRF / Instant-NGP
// captures, rigs, synthetic renders), as COLMAP's point_triangulator does
// for a fixed reconstruction (Schönberger & Frahm 2016 §4.5), with our own
// matches: SIFT features (Lowe 2004) per view; each view matched with its
// nearest facing neighbours, guided by the epipolar geometry the known poses
// give (a candidate must lie within `epipolar_px` of the epipolar line, then
// pass the descriptor distance and ratio tests); matches chained into tracks;
// each track triangulated (linear DLT, then Gauss-Newton on the reprojection
// error), its worst observations dropped while they reproject farther than
// `reprojection_px`, kept when its rays meet at `min_angle_deg` or more.
//
// Pixel coordinates are the scene's (COLMAP: pixel centres at integer + 0.5).
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace ibrflow::scene_triangulate {

struct TriangulateOptions {
  int max_features = 4000;       // SIFT features per view
  int neighbours = 6;            // views each view is matched with
  double max_axis_deg = 75;      // views whose optical axes differ more are not matched
  double max_distance = 0.7;     // descriptor distance (unit-length SIFT) of a match
  double ratio = 0.8;            // best / second best distance among a feature's epipolar candidates
  double epipolar_px = 2.0;      // largest distance to the epipolar line
  double reprojection_px = 2.0;  // largest reprojection error of a kept observation
  double min_angle_deg = 2.0;    // smallest largest angle between a point's rays
  // Views a point must be seen in. Two views cannot tell a match from a
  // look-alike elsewhere on its epipolar line (on the synthetic street a
  // third of the 2-view points were more than 5 % off in depth).
  int min_track = 3;
};

struct ViewFeatures {
  std::vector<Eigen::Vector2d> xy;  // the scene's pixel convention
  cv::Mat descriptors;              // CV_32F, one unit-length row per feature
};

// At most `max_features` SIFT features of an 8-bit BGR or grey image.
ViewFeatures detect_features(const cv::Mat& image, int max_features);

// Unordered view pairs (a < b) to match: for each view, its `neighbours`
// nearest cameras (by centre distance) whose optical axes are within
// `max_axis_deg` of its own and whose centres differ.
std::vector<std::pair<int, int>> choose_pairs(const std::vector<data::Camera>& cameras, int neighbours,
                                              double max_axis_deg);

// F with x_b^T F x_a = 0 for the homogeneous pixels of one world point in
// cameras a and b. Zero when the centres coincide (no epipolar geometry).
Eigen::Matrix3d fundamental(const data::Camera& a, const data::Camera& b);

// Matches (index in a, index in b): for each feature of a, the candidates
// of b within `epipolar_px` of its epipolar line; the nearest descriptor
// is kept when within `max_distance` and, if there is a second candidate,
// at most `ratio` of its distance; a feature of b matched twice keeps only
// its nearest.
std::vector<std::pair<int, int>> match_pair(const ViewFeatures& a, const ViewFeatures& b, const Eigen::Matrix3d& F,
                                            const TriangulateOptions& o);

struct TrackFit {
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
  std::vector<data::Observation> kept;  // the observations it reprojects within reprojection_px
  double mean_error_px = 0;
  double angle_deg = 0;  // largest angle between two of its rays
};
enum class Rejected { None, TooFewViews, Degenerate, Reprojection, Angle };

// Triangulates one track (at most one observation per view). Returns the
// fit, or nullopt with the reason in `why`.
std::optional<TrackFit> triangulate_track(const std::vector<data::Camera>& cameras,
                                          std::vector<data::Observation> track, const TriangulateOptions& o,
                                          Rejected* why = nullptr);

struct TriangulateStats {
  std::vector<int> features;  // per view
  std::size_t pairs = 0, matches = 0, tracks = 0;
  std::size_t conflicting = 0;  // tracks holding two features of one view (split off)
  std::size_t rejected_degenerate = 0, rejected_reprojection = 0, rejected_angle = 0, too_short = 0;
  double mean_track = 0, mean_error_px = 0;
};

// Points with tracks and colours (from `images`, BGR in camera order) for
// the scene's cameras. `cancelled` is polled between views and pairs; when
// it returns true the function returns what it has (the caller discards).
std::vector<data::ScenePoint> triangulate_scene(const std::vector<data::Camera>& cameras,
                                                const std::vector<cv::Mat>& images, const TriangulateOptions& o,
                                                TriangulateStats* stats = nullptr,
                                                const std::function<bool()>& cancelled = {});

}  // namespace ibrflow::scene_triangulate
