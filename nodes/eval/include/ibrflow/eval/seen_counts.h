// How many training views see the surface behind each pixel of a held-out
// view: the pixel's 3D point (from a depth map in the held-out camera) is
// projected into every training camera; it counts when it lands inside the
// image, in front of the camera and, where that camera has a depth map, not
// behind its surface (Z <= depth * (1 + tolerance); pixels of the training
// depth map without depth do not occlude). Without training depth the test is
// the frustum only. A pixel seen by fewer than two views cannot be
// triangulated or blended (thesis ch. 3: every method needs the surface in
// its source views), so its error says nothing about the renderer.
//
// On real photos the only geometry is the training scene's sparse points,
// each triangulated from >= 2 training views (scene.split keeps those), so
// there the share seen by >= 2 views is close to the share with geometry at
// all: it says how much of the frame the training capture reconstructed; the
// rest is sky, surfaces only the held-out photo shows, and gaps between points.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

namespace ibrflow::eval {

inline constexpr int kNoGeometry = -1;  // count of a pixel without depth

// CV_32S counts (kNoGeometry where depth is 0 or not finite) of the pixels of
// `view` with camera-space depth `depth` (CV_32F, the view's size).
// `training_depth[i]` is camera i's depth map (its size) or empty (frustum
// only); std::invalid_argument naming the camera when sizes differ.
cv::Mat seen_counts(const data::Camera& view, const cv::Mat& depth, const std::vector<data::Camera>& training,
                    const std::vector<cv::Mat>& training_depth, double tolerance);

// Depth map (CV_32F, 0 = none) of `cam` from points drawn as discs of
// `radius_px`, nearest first: the geometry of a real capture, where only
// sparse points exist. Pixels more than radius_px from every projected point
// have no depth.
cv::Mat splat_depth(const data::Camera& cam, const std::vector<Eigen::Vector3d>& points, double radius_px);

// Share of all pixels with count >= k; 0 for an empty map.
double share_at_least(const cv::Mat& counts, int k);
// Share of pixels with geometry (count != kNoGeometry).
double geometry_share(const cv::Mat& counts);
// 255 where count >= k.
cv::Mat mask_at_least(const cv::Mat& counts, int k);

// The colour-coded map (BGR): no geometry mid grey, 0 views black, 1 view red,
// 2 views and more COLORMAP_VIRIDIS from dark purple (2) to yellow (10 and more).
cv::Mat seen_map_image(const cv::Mat& counts);

}  // namespace ibrflow::eval
