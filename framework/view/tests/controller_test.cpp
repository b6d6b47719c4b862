// The hosts' camera: moves are in the camera frame, turns keep the centre and
// an orthonormal frame, snapping is exact, keys reach the view's modes and
// switches, and keyframes go into the recorded path.
#include "ibrflow/view/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

using namespace ibrflow;
using namespace ibrflow::view;

namespace {

ViewCamera camera_at(double x, double y, double z) {
  ViewCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 50;
  c.cx = 32;
  c.cy = 24;
  c.t = {-x, -y, -z};
  return c;
}

void expect_centre(const ViewCamera& c, double x, double y, double z, double tol = 1e-9) {
  const auto p = c.centre();
  EXPECT_NEAR(p[0], x, tol);
  EXPECT_NEAR(p[1], y, tol);
  EXPECT_NEAR(p[2], z, tol);
}

// A view with two modes (the second unavailable) and one switch.
class FakeView : public NodeView {
 public:
  std::vector<ViewMode> modes() const override { return {{"A", "", true, ""}, {"B", "", false, "B needs x"}}; }
  std::string mode() const override { return mode_; }
  void set_mode(const std::string& m) override { mode_ = m; }
  std::vector<ViewSwitch> switches() const override { return {{"grid", "", grid_, 'G'}}; }
  void set_switch(const std::string& n, bool on) override {
    if (n != "grid") throw std::invalid_argument("unknown switch '" + n + "'");
    grid_ = on;
  }
  std::vector<ViewCamera> anchors() const override { return {camera_at(0, 0, 0)}; }
  ViewFrame render(const ViewCamera&) override { return {}; }
  std::string mode_ = "A";
  bool grid_ = false;
};

}  // namespace

TEST(CameraController, ForwardMovesAlongTheViewingDirection) {
  CameraController f({camera_at(1, 2, 3)});
  f.move(0, 0, 0.5);
  expect_centre(f.camera(), 1, 2, 3.5);
  f.turn(M_PI / 2, 0);  // now looking along +x
  f.move(0, 0, 1);
  expect_centre(f.camera(), 2, 2, 3.5);
}

TEST(CameraController, TurnsKeepTheCentreAndAnOrthonormalFrame) {
  CameraController f({camera_at(0.5, -1, 2)});
  for (int i = 0; i < 10000; ++i) f.turn(0.001, 0.0007);
  const auto& R = f.camera().R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += R[i * 3 + k] * R[j * 3 + k];
      EXPECT_NEAR(d, i == j ? 1.0 : 0.0, 1e-12);
    }
  expect_centre(f.camera(), 0.5, -1, 2);
}

TEST(CameraController, NonFiniteInputIsIgnored) {
  CameraController f({camera_at(0, 0, 0)});
  f.move(std::nan(""), 0, 0);
  f.turn(INFINITY, 0);
  f.wheel(std::nan(""));
  EXPECT_EQ(f.camera(), camera_at(0, 0, 0));
  EXPECT_EQ(f.speed(), 1.0);
  EXPECT_FALSE(f.fly([](int) { return false; }, std::nan(""), 0, 0, 0));
}

TEST(CameraController, NoAnchorIsRefused) { EXPECT_THROW(CameraController({}), std::invalid_argument); }

TEST(CameraController, SnapWrapsAndNearestAnchor) {
  CameraController f({camera_at(0, 0, 0), camera_at(1, 0, 0), camera_at(2, 0, 0)});
  EXPECT_DOUBLE_EQ(f.spacing(), 1.0);
  f.move(1.2, 0, 0);
  EXPECT_EQ(nearest_anchor(f.anchors(), f.camera()), 1);
  f.snap_nearest();
  EXPECT_EQ(f.camera(), camera_at(1, 0, 0));
  f.snap(-1);
  EXPECT_EQ(f.anchor(), 2);
  EXPECT_EQ(anchor_spacing({camera_at(0, 0, 0)}), 1.0);
  EXPECT_EQ(anchor_spacing({camera_at(0, 0, 0), camera_at(0, 0, 0)}), 1.0);  // coincident: floored
}

TEST(CameraController, HeldKeysMoveByTimeAndSpeed) {
  CameraController f({camera_at(0, 0, 0), camera_at(2, 0, 0)});  // spacing 2
  std::set<int> held = {'W'};
  auto down = [&](int k) { return held.count(k) > 0; };
  EXPECT_TRUE(f.fly(down, 0.5));
  expect_centre(f.camera(), 0, 0, 1.0);  // 1 x spacing per second
  held = {'W', key::LeftShift};
  f.fly(down, 0.5);
  expect_centre(f.camera(), 0, 0, 5.0);  // Shift: 4x
  f.wheel(1);
  EXPECT_DOUBLE_EQ(f.speed(), 1.25);
  held.clear();
  EXPECT_FALSE(f.fly(down, 0.5));
}

TEST(CameraController, GlideGoesHalfWayToTheNextAnchor) {
  CameraController f({camera_at(0, 0, 0), camera_at(4, 0, 0)});
  f.glide(0, 5);
  expect_centre(f.camera(), 0, 0, 0);
  f.glide(4, 5);
  expect_centre(f.camera(), 2, 0, 0);
  f.glide(9, 5);  // clamped
  expect_centre(f.camera(), 2, 0, 0);
}

TEST(CameraController, KeysReachModesSwitchesAnchorsAndThePath) {
  FakeView v;
  CameraController c({camera_at(0, 0, 0), camera_at(1, 0, 0)});
  bool changed = false;
  EXPECT_EQ(press_key('2', c, v, changed), "B: B needs x");
  EXPECT_FALSE(changed);
  EXPECT_EQ(v.mode(), "A");
  EXPECT_EQ(press_key('1', c, v, changed), "mode A");
  EXPECT_TRUE(changed);
  EXPECT_EQ(press_key('9', c, v, changed), "");  // no ninth mode
  EXPECT_EQ(press_key('G', c, v, changed), "grid on");
  EXPECT_TRUE(v.grid_);
  EXPECT_EQ(press_key('N', c, v, changed), "input view 1");
  EXPECT_EQ(c.camera(), camera_at(1, 0, 0));
  press_key('K', c, v, changed);
  press_key(key::PageUp, c, v, changed);
  EXPECT_EQ(press_key('K', c, v, changed), "path: 2 keyframe(s)");
  ASSERT_EQ(c.path().keys.size(), 2u);
  EXPECT_EQ(c.path().keys[0].camera, camera_at(1, 0, 0));
  EXPECT_EQ(c.path().keys[1].camera, camera_at(0, 0, 0));
  EXPECT_GT(c.path().keys[1].time, c.path().keys[0].time);
  press_key(key::Backspace, c, v, changed);
  EXPECT_TRUE(c.path().keys.empty());
}
