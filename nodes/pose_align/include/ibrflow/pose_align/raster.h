// A posed mesh seen by one camera, on the CPU: its mask and depth (a
// z-buffer), and the points of its silhouette with their outward normals
// and the model point under each. What the alignment (thesis §4.5.2) and the
// morph match against image edges; small enough (a car at half resolution)
// that no GL context is needed.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

namespace ibrflow::pose_align {

// The camera of an image resized by `s` (pixel edges at integers scale with
// the image, so fx, fy, cx, cy all scale by s).
data::Camera scaled_camera(const data::Camera& c, double s);

struct Raster {
  cv::Mat mask;   // CV_8U, 255 where the mesh covers the pixel centre
  cv::Mat depth;  // CV_32F camera z, 0 where empty
  cv::Mat face;   // CV_32S triangle index, -1 where empty
  cv::Rect box;   // bounding box of the mask (empty when nothing is seen)
};

// `vertices` are in world coordinates. Triangles with a vertex behind
// `near` (camera z) are skipped: a car the camera stands inside or behind
// is not aligned in that view.
Raster rasterize(const std::vector<Eigen::Vector3d>& vertices, const std::vector<Eigen::Vector3i>& faces,
                 const data::Camera& c, double near = 1e-3);

struct ContourPoint {
  Eigen::Vector2d px;      // on the outline: a boundary pixel centre moved half a pixel out
  Eigen::Vector2d normal;  // unit, pointing out of the mask
  Eigen::Vector3d X;       // the mesh point under it, world
  double depth = 0;        // its camera z
};

// The gradient of the mask smoothed by a Gaussian (sigma 1.5 px): it rises
// inwards, so minus it is the outline's outward normal.
struct MaskGradient {
  cv::Mat gx, gy;  // CV_32F
};
MaskGradient mask_gradient(const cv::Mat& mask);

// Boundary pixels of the mask every `step` pixels along each contour, their
// normals from `g` (the raster's mask_gradient); pixels where the gradient
// vanishes (thin slivers) are left out.
std::vector<ContourPoint> silhouette(const Raster& r, const data::Camera& c, int step, const MaskGradient& g);
inline std::vector<ContourPoint> silhouette(const Raster& r, const data::Camera& c, int step) {
  return silhouette(r, c, step, mask_gradient(r.mask));
}

// The mesh's vertices through a 4x4 transform.
std::vector<Eigen::Vector3d> transformed(const std::vector<Eigen::Vector3d>& v, const Eigen::Matrix4d& T);

// Intersection over union of two masks of one size; 0 when both are empty.
double mask_iou(const cv::Mat& a, const cv::Mat& b);

}  // namespace ibrflow::pose_align
