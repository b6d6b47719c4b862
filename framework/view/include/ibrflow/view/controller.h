// The host-side camera and input controller of node views (ibrflow/view.h):
// one free-flying pinhole camera, snapping to the view's anchor cameras, and
// one set of key bindings, shared by both hosts (`ibrflow view` and the
// editor's panel) so a user flies the same way in each.
//
// Keys are GLFW's key codes (printable keys are their upper-case ASCII
// codes), which Dear ImGui's GLFW backend also uses; the controller itself
// includes no window-system header.
//
//   W/S forward/back, A/D left/right, Q/E up/down, Shift 4x faster,
//   arrows or left-drag look, mouse wheel speed;
//   N/P or PageDown/PageUp next/previous anchor, Space nearest anchor;
//   1-9 the view's modes in order; the view's switch keys toggle them;
//   K adds the camera to the recorded path, Backspace clears the path.
#pragma once

#include "ibrflow/view.h"
#include "ibrflow/view/camera_path.h"

#include <functional>
#include <string>
#include <vector>

namespace ibrflow::view {

// GLFW's codes of the non-printable keys the controller uses.
namespace key {
inline constexpr int Space = 32, Backspace = 259, Right = 262, Left = 263, Down = 264, Up = 265, PageUp = 266,
                     PageDown = 267, LeftShift = 340, RightShift = 344;
}

// One line per binding, for --help and the panel's hint.
std::string key_help();

class CameraController {
 public:
  // Starts at anchors[0]; throws std::invalid_argument when there is none.
  explicit CameraController(std::vector<ViewCamera> anchors);

  // Held keys (`down(key)`) and a mouse drag of (dx, dy) screen pixels shown
  // at `zoom` screen pixels per image pixel move the camera by `dt` seconds'
  // worth. True when the camera moved.
  bool fly(const std::function<bool(int)>& down, double dt, double drag_dx = 0, double drag_dy = 0, double zoom = 1);
  void wheel(double steps);  // speed x 1.25 per step

  // Moves in the camera's own frame (+x right, +y down, +z forward) and turns
  // by yaw (right) and pitch (down) in radians, keeping the centre; the
  // rotation stays orthonormal. Non-finite input is ignored.
  void move(double x, double y, double z);
  void turn(double yaw, double pitch);

  void snap(int anchor);  // wraps around
  void snap_nearest();
  // Scripted runs: `frame` of `frames` on the way from the current anchor
  // half-way to the next, so they exercise cameras between the inputs.
  void glide(int frame, int frames);

  const ViewCamera& camera() const { return cam_; }
  const std::vector<ViewCamera>& anchors() const { return anchors_; }
  int anchor() const { return anchor_; }
  double spacing() const { return spacing_; }  // median anchor spacing, floored
  double speed() const { return speed_; }      // x spacing per second

  // Path recording: keyframes `seconds_per_key` apart.
  void add_keyframe(double seconds_per_key = 1.5);
  void clear_path() { path_.keys.clear(); }
  const CameraPath& path() const { return path_; }

 private:
  std::vector<ViewCamera> anchors_;
  ViewCamera cam_;
  int anchor_ = 0;
  double spacing_ = 1, speed_ = 1;
  CameraPath path_;
};

// A key press for a view: anchors, modes (1-9), the view's switches, path
// keys. Returns what to tell the user ("mode PLAN", or why a mode is not
// available); empty when the key means nothing. `changed` is set when the
// next frame differs.
std::string press_key(int key, CameraController& camera, NodeView& view, bool& changed);

// The index of the anchor nearest to `c` by centre distance (0 when empty).
int nearest_anchor(const std::vector<ViewCamera>& anchors, const ViewCamera& c);
// Median distance between consecutive anchor centres, floored at a usable step.
double anchor_spacing(const std::vector<ViewCamera>& anchors);

}  // namespace ibrflow::view
