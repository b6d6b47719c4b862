// The viewer's free camera: a pinhole camera (intrinsics of the input views)
// moved by keys and mouse. Kept apart from the window so its maths is tested
// without a display.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>

#include <vector>

namespace ibrflow::viewer {

class FlyCamera {
 public:
  // Starts at `start` (intrinsics and pose); `scale` is the scene's typical
  // camera spacing, so one second of W moves a comparable distance.
  FlyCamera(const data::Camera& start, double scale);

  // Moves in the camera's own frame: +x right, +y down, +z forward.
  void move(const Eigen::Vector3d& camera_frame_step);
  // Turns by yaw (about the camera's y axis, positive to the right) and pitch
  // (about its x axis, positive down), in radians; pitch is not clamped since
  // an IBR viewer may look anywhere, but the frame stays orthonormal.
  void turn(double yaw, double pitch);
  // Becomes exactly this camera (snap to an input view).
  void snap(const data::Camera& c);

  const data::Camera& camera() const { return cam_; }
  double scale() const { return scale_; }
  void set_scale(double s);

 private:
  data::Camera cam_;
  double scale_ = 1;
};

// The index of the input camera nearest to `c` by centre distance (0 for an
// empty list, so callers check the size first).
int nearest_camera(const std::vector<data::Camera>& cams, const data::Camera& c);
// Median distance between consecutive input camera centres, floored so a
// single camera or coincident cameras still give a usable step.
double camera_spacing(const std::vector<data::Camera>& cams);

}  // namespace ibrflow::viewer
