// The per-car picture of the report: three panels of one height, side by
// side: the photo around the car with the chain's box (green) and the true
// amodal box (white), the retrieved model's render, and the photo with the
// posed model's projected outline (red).
#pragma once

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace ibrflow::eval_objects {

// The convex hull of the vertices in front of the camera, in pixels; empty
// when none is.
std::vector<cv::Point2f> projected_outline(const std::vector<Eigen::Vector3d>& vertices,
                                           const Eigen::Matrix4d& model_to_world, const data::Camera& cam);

// `render` and `outline` may be empty (a grey panel, a photo without
// outline). Empty when the boxes leave nothing of the photo.
cv::Mat car_crop(const cv::Mat& photo, const data::Box& true_box, const std::optional<data::Box>& detected,
                 const cv::Mat& render, const std::vector<cv::Point2f>& outline, int height);

}  // namespace ibrflow::eval_objects
