#include "ibrflow/view/controller.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ibrflow::view {
namespace {

using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Mat3 rotation(const ViewCamera& c) { return Eigen::Map<const Mat3>(c.R.data()); }
Eigen::Vector3d centre(const ViewCamera& c) { return Eigen::Map<const Eigen::Vector3d>(c.centre().data()); }

void set_pose(ViewCamera& c, const Mat3& R, const Eigen::Vector3d& centre) {
  Eigen::Map<Mat3>(c.R.data()) = R;
  Eigen::Map<Eigen::Vector3d>(c.t.data()) = -R * centre;
}

// Held movement keys: sign along a camera axis (x right, y down, z forward).
struct KeyAxis {
  int key, axis;
  double sign;
};
constexpr KeyAxis kMoveKeys[] = {{'W', 2, 1}, {'S', 2, -1}, {'D', 0, 1}, {'A', 0, -1}, {'E', 1, -1}, {'Q', 1, 1}};
// Look keys: 0 yaw (right), 1 pitch (down).
constexpr KeyAxis kLookKeys[] = {{key::Right, 0, 1}, {key::Left, 0, -1}, {key::Down, 1, 1}, {key::Up, 1, -1}};
constexpr double kTurnPerSecond = 0.8;  // radians

}  // namespace

std::string key_help() {
  return "W/S forward/back, A/D left/right, Q/E up/down (Shift: 4x), arrows or drag: look, wheel: speed\n"
         "N/P or PageDown/PageUp: next/previous input view, Space: nearest input view\n"
         "1-9: the view's modes, its switch keys toggle them\n"
         "K: add the camera to the recorded path, Backspace: clear the path";
}

CameraController::CameraController(std::vector<ViewCamera> anchors) : anchors_(std::move(anchors)) {
  if (anchors_.empty()) throw std::invalid_argument("the view has no anchor camera to start from");
  spacing_ = anchor_spacing(anchors_);
  snap(0);
}

bool CameraController::fly(const std::function<bool(int)>& down, double dt, double drag_dx, double drag_dy,
                           double zoom) {
  if (!std::isfinite(dt) || dt < 0) dt = 0;
  const bool fast = down(key::LeftShift) || down(key::RightShift);
  const double step = speed_ * spacing_ * dt * (fast ? 4.0 : 1.0);
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const KeyAxis& k : kMoveKeys)
    if (down(k.key)) m[k.axis] += k.sign * step;
  Eigen::Vector2d look = Eigen::Vector2d::Zero();
  for (const KeyAxis& k : kLookKeys)
    if (down(k.key)) look[k.axis] += k.sign * kTurnPerSecond * dt;
  // A drag turns by the angle the image pixels under the mouse subtend.
  const double f = cam_.fx > 0 && std::isfinite(zoom) && zoom > 0 ? cam_.fx * zoom : 1.0;
  look += Eigen::Vector2d(drag_dx, drag_dy) / f;
  const bool moved = !m.isZero() || !look.isZero();
  if (moved) {
    move(m.x(), m.y(), m.z());
    turn(look[0], look[1]);
  }
  return moved;
}

void CameraController::wheel(double steps) {
  if (std::isfinite(steps)) speed_ = std::clamp(speed_ * std::pow(1.25, steps), 1e-3, 1e3);
}

void CameraController::move(double x, double y, double z) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return;
  // x_c = R X + t: moving the centre by R^T step shifts t by -step.
  cam_.t[0] -= x;
  cam_.t[1] -= y;
  cam_.t[2] -= z;
}

void CameraController::turn(double yaw, double pitch) {
  if (!std::isfinite(yaw) || !std::isfinite(pitch)) return;
  const Eigen::Vector3d c = centre(cam_);
  // Rotations in the camera frame, R' = Q R; pitch is not clamped, as an IBR
  // viewer may look anywhere.
  const Eigen::Matrix3d Q =
      (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  Eigen::Matrix3d R = Q * rotation(cam_);
  // Re-orthonormalise: many small turns must not drift into a shear.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  set_pose(cam_, R, c);
}

void CameraController::snap(int i) {
  const int n = static_cast<int>(anchors_.size());
  anchor_ = ((i % n) + n) % n;
  cam_ = anchors_[static_cast<std::size_t>(anchor_)];
}

void CameraController::snap_nearest() { snap(nearest_anchor(anchors_, cam_)); }

void CameraController::glide(int frame, int frames) {
  const int from = anchor_;
  const ViewCamera& a = anchors_[static_cast<std::size_t>(from)];
  const ViewCamera& b = anchors_[static_cast<std::size_t>(from + 1) % anchors_.size()];
  const double f = frames > 1 ? 0.5 * std::clamp(frame, 0, frames - 1) / (frames - 1) : 0.0;
  cam_ = a;
  set_pose(cam_, rotation(a), (1 - f) * centre(a) + f * centre(b));
}

void CameraController::add_keyframe(double seconds_per_key) {
  const double dt = std::isfinite(seconds_per_key) && seconds_per_key > 0 ? seconds_per_key : 1.5;
  const double t = path_.keys.empty() ? 0.0 : path_.keys.back().time + dt;
  path_.keys.push_back({t, cam_});
}

int nearest_anchor(const std::vector<ViewCamera>& anchors, const ViewCamera& c) {
  int best = 0;
  double bd = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = centre(c);
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    const double d = (centre(anchors[i]) - p).squaredNorm();
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

double anchor_spacing(const std::vector<ViewCamera>& anchors) {
  std::vector<double> d;
  for (std::size_t i = 1; i < anchors.size(); ++i) d.push_back((centre(anchors[i]) - centre(anchors[i - 1])).norm());
  if (d.empty()) return 1.0;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  const double m = d[d.size() / 2];
  return std::isfinite(m) && m > 1e-9 ? m : 1.0;
}

std::string press_key(int k, CameraController& camera, NodeView& view, bool& changed) {
  changed = false;
  if (k == 'N' || k == key::PageDown || k == 'P' || k == key::PageUp) {
    camera.snap(camera.anchor() + (k == 'N' || k == key::PageDown ? 1 : -1));
    changed = true;
    return "input view " + std::to_string(camera.anchor());
  }
  if (k == key::Space) {
    camera.snap_nearest();
    changed = true;
    return "input view " + std::to_string(camera.anchor());
  }
  if (k >= '1' && k <= '9') {
    const auto modes = view.modes();
    const auto i = static_cast<std::size_t>(k - '1');
    if (i >= modes.size()) return {};
    if (!modes[i].available) return modes[i].name + ": " + modes[i].why_not;
    view.set_mode(modes[i].name);
    changed = true;
    return "mode " + modes[i].name;
  }
  if (k == 'K') {
    camera.add_keyframe();
    return "path: " + std::to_string(camera.path().keys.size()) + " keyframe(s)";
  }
  if (k == key::Backspace) {
    camera.clear_path();
    return "path cleared";
  }
  for (const ViewSwitch& s : view.switches())
    if (s.key != 0 && k == static_cast<unsigned char>(s.key)) {
      view.set_switch(s.name, !s.on);
      changed = true;
      return s.name + (s.on ? " off" : " on");
    }
  return {};
}

}  // namespace ibrflow::view
