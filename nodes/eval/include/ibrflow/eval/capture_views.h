// Whether a held-out view lies between training views along the capture
// (interpolated) or beyond them (extrapolated).
//
// IBR interpolates between input views; a held-out view at the end of a
// capture arc shows content no training photo saw, and its score measures
// that, not the renderer (the leave-one-out protocols of Hedman et al., "Deep
// blending", SIGGRAPH Asia 2018, and Mildenhall et al., "Local light field
// fusion", SIGGRAPH 2019, hold out views inside the capture for this reason).
//
// Rule: the capture's axis is the principal axis of the training camera
// centres (largest eigenvector of their scatter about the coordinate-wise
// median, which one stray camera moves less than the mean). Each centre is
// projected onto the axis; a held-out view is interpolated when at least one
// training centre lies strictly on each side of its projection (by more than
// 1e-6 of the training centres' extent along the axis), else extrapolated.
// Degenerate layouts have no axis, and every view is extrapolated (nothing
// brackets it): no training camera, one training camera, or centres that
// coincide (spread <= 1e-9 of their distance from the origin + 1). The rule
// looks along one direction only: for a grid or a ring of cameras it judges
// along the longest extent.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ibrflow::eval {

struct CaptureAxis {
  bool valid = false;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero(), direction = Eigen::Vector3d::UnitX();
  double lo = 0, hi = 0;  // extent of the training centres along the axis
  std::string note;       // why there is no axis, when !valid
};

CaptureAxis capture_axis(const std::vector<Eigen::Vector3d>& training_centres);

struct ViewPlacement {
  bool interpolated = false;
  double position = 0;        // along the axis: 0 at the training centres' lo end, 1 at hi; 0 without an axis
  int before = 0, after = 0;  // training centres strictly on each side
};

ViewPlacement place_view(const CaptureAxis& axis, const std::vector<Eigen::Vector3d>& training_centres,
                         const Eigen::Vector3d& centre);

inline const char* view_class_name(bool interpolated) { return interpolated ? "interpolated" : "extrapolated"; }

}  // namespace ibrflow::eval
