// A picture of a scene seen from above: points in their colours, cameras as
// a dot with a wedge of their horizontal field of view. "Above" is the
// cameras' mean up direction (-Y of each camera in our convention), with the
// mean viewing direction pointing up the picture.
#pragma once

#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

namespace ibrflow::scene_import {

struct TopView {
  cv::Mat image;                       // BGR 8-bit, longer side `size`
  Eigen::Vector3d up, right, forward;  // world axes of the picture
  // World point -> picture pixel (centres at integer + 0.5).
  double scale = 1, a0 = 0, b0 = 0;
  Eigen::Vector2d pixel(const Eigen::Vector3d& X) const;
};

// Fitted to the cameras and the central 96 % of the points, so a few far
// outliers do not shrink everything else to a dot. size >= 16.
TopView draw_topview(const data::Scene& scene, int size = 1024);

}  // namespace ibrflow::scene_import
