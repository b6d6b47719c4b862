#include "ibrflow/view/camera_path.h"

#include "ibrflow/fsutil.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace ibrflow;
using namespace ibrflow::view;

namespace {

using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// A camera at `centre` turned by `yaw` (rad) about the world Y axis.
ViewCamera camera(const Eigen::Vector3d& centre, double yaw, double f = 100) {
  ViewCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = f;
  c.cx = 32;
  c.cy = 24;
  const RowMajor3 R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).matrix().transpose();
  Eigen::Map<RowMajor3>(c.R.data()) = R;
  Eigen::Map<Eigen::Vector3d>(c.t.data()) = -(R * centre);
  return c;
}

CameraPath four_keys() {
  CameraPath p;
  p.keys = {{0.0, camera({0, 0, 0}, 0)},
            {1.0, camera({1, 0, 0.2}, 0.3)},
            {2.5, camera({2, 0.1, 0}, -0.2, 120)},
            {3.0, camera({2.5, 0, -0.5}, 0.1)}};
  return p;
}

Eigen::Vector3d centre(const ViewCamera& c) {
  const auto C = c.centre();
  return {C[0], C[1], C[2]};
}

double orthonormality_error(const ViewCamera& c) {
  const RowMajor3 R = Eigen::Map<const RowMajor3>(c.R.data());
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

std::string error_of(auto&& fn) { return test::error_of<std::invalid_argument>(fn); }

}  // namespace

TEST(CameraPath, PassesThroughEveryKeyExactly) {
  const CameraPath p = four_keys();
  for (const auto& k : p.keys) EXPECT_EQ(sample_path(p, k.time), k.camera) << k.time;
  // ... and continuously: just beside a key the camera is just beside it.
  for (std::size_t i = 1; i + 1 < p.keys.size(); ++i)
    for (double dt : {-1e-7, 1e-7})
      EXPECT_LT((centre(sample_path(p, p.keys[i].time + dt)) - centre(p.keys[i].camera)).norm(), 1e-5);
}

TEST(CameraPath, InterpolatesBetweenKeys) {
  const CameraPath p = four_keys();
  const ViewCamera mid = sample_path(p, 2.75);
  EXPECT_DOUBLE_EQ(mid.fx, 110);  // linear from 120 to 100
  EXPECT_EQ(mid.width, 64);
  // Slerp halfway between yaw -0.2 and 0.1: yaw -0.05.
  const RowMajor3 R = Eigen::Map<const RowMajor3>(mid.R.data());
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(R.transpose()));
  EXPECT_NEAR(aa.angle() * aa.axis().y(), -0.05, 1e-12);
  // A straight, evenly timed line of keys stays on the line.
  CameraPath line;
  for (int i = 0; i < 4; ++i) line.keys.push_back({double(i), camera({double(i), 0, 0}, 0)});
  for (double t = 0; t <= 3; t += 0.1) {
    const Eigen::Vector3d c = centre(sample_path(line, t));
    EXPECT_NEAR(c.y(), 0, 1e-12);
    EXPECT_NEAR(c.z(), 0, 1e-12);
    EXPECT_NEAR(c.x(), t, 1e-9) << t;
  }
}

TEST(CameraPath, SlerpStaysOrthonormalAndTakesTheShortArc) {
  CameraPath p;
  p.keys = {{0, camera({0, 0, 0}, 0)}, {1, camera({1, 0, 0}, 3.0)}, {2, camera({2, 0, 0}, -3.0)}};
  for (double t = 0; t <= 2; t += 0.01) {
    const ViewCamera c = sample_path(p, t);
    EXPECT_LT(orthonormality_error(c), 1e-12) << t;
    const RowMajor3 R = Eigen::Map<const RowMajor3>(c.R.data());
    EXPECT_GT(R.determinant(), 0);
    // Yaw 3.0 to -3.0 the short way (through pi), never back through 0.
    const Eigen::Vector3d fwd = R.transpose() * Eigen::Vector3d::UnitZ();
    if (t > 1) {
      EXPECT_GT(std::abs(std::atan2(fwd.x(), fwd.z())), 2.9) << t;
    }
  }
}

TEST(CameraPath, ClampsTimeAndOneKeyIsThatCamera) {
  const CameraPath p = four_keys();
  EXPECT_EQ(sample_path(p, -5), p.keys.front().camera);
  EXPECT_EQ(sample_path(p, 99), p.keys.back().camera);
  CameraPath one;
  one.keys = {{2.0, camera({1, 2, 3}, 0.4)}};
  EXPECT_EQ(sample_path(one, 0), one.keys[0].camera);
  EXPECT_EQ(sample_path(one, 7), one.keys[0].camera);
  EXPECT_EQ(one.duration(), 0);
  EXPECT_EQ(path_frames(one, 24).size(), 1u);
  EXPECT_NE(error_of([&] { sample_path(p, std::nan("")); }).find("NaN"), std::string::npos);
}

TEST(CameraPath, FrameCountIsFloorOfDurationTimesFpsPlusOne) {
  const CameraPath p = four_keys();  // 3 s
  for (double fps : {1.0, 2.5, 24.0, 25.0, 30.0, 7.3}) {
    const auto frames = path_frames(p, fps);
    EXPECT_EQ(frames.size(), static_cast<std::size_t>(std::floor(3.0 * fps + 1e-9)) + 1) << fps;
    EXPECT_EQ(frames.front(), p.keys.front().camera);
    const auto times = frame_times(p, fps);
    ASSERT_EQ(times.size(), frames.size());
    for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(times[i], static_cast<double>(i) / fps, 1e-12);
  }
  EXPECT_EQ(path_frames(p, 24).back(), p.keys.back().camera);  // 3 s * 24 lands on the last key
  for (double bad : {0.0, -1.0, std::nan(""), double(INFINITY)})
    EXPECT_NE(error_of([&] { path_frames(p, bad); }).find("fps"), std::string::npos) << bad;
  EXPECT_NE(error_of([&] { frame_times(p, 1e9); }).find("frames"), std::string::npos);
}

TEST(CameraPath, CoincidentCentresTurnInPlace) {
  CameraPath p;
  p.keys = {
      {0, camera({0, 0, 0}, 0)}, {1, camera({0, 0, 0}, 0.5)}, {2, camera({1, 0, 0}, 0.5)}, {3, camera({1, 0, 0}, 0.5)}};
  for (double t = 0; t <= 3; t += 0.05) {
    const Eigen::Vector3d c = centre(sample_path(p, t));
    EXPECT_TRUE(c.allFinite()) << t;
    if (t <= 1) {
      EXPECT_LT(c.norm(), 1e-12) << t;
    }
    if (t >= 2) {
      EXPECT_LT((c - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12) << t;
    }
  }
}

TEST(CameraPath, JsonRoundTripsExactly) {
  const CameraPath p = four_keys();
  const CameraPath back = camera_path_from_json(to_json(p), "mem");
  ASSERT_EQ(back.keys.size(), p.keys.size());
  for (std::size_t i = 0; i < p.keys.size(); ++i) {
    EXPECT_EQ(back.keys[i].time, p.keys[i].time);
    EXPECT_EQ(back.keys[i].camera, p.keys[i].camera);
  }
  test::TempDir d;
  write_camera_path(d.path() / "path.json", p);
  const CameraPath file = read_camera_path(d.path() / "path.json");
  EXPECT_EQ(to_json(file), to_json(p));
  EXPECT_FALSE(std::filesystem::exists(d.path() / "path.json.tmp"));
}

TEST(CameraPath, RotationRoundOffIsRepairedAndNonRotationsRefused) {
  json j = to_json(four_keys());
  for (auto& v : j["keyframes"][1]["R"]) v = std::round(v.get<double>() * 1e4) / 1e4;  // 4 digits
  const CameraPath p = camera_path_from_json(j, "p.json");
  EXPECT_LT(orthonormality_error(p.keys[1].camera), 1e-12);
  j["keyframes"][1]["R"] = {2, 0, 0, 0, 1, 0, 0, 0, 1};
  EXPECT_EQ(error_of([&] { camera_path_from_json(j, "p.json"); }).rfind("p.json: keyframes[1].R: not a rotation", 0),
            0u);
  j["keyframes"][1]["R"] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};  // a reflection
  EXPECT_NE(error_of([&] { camera_path_from_json(j, "p.json"); }).find("keyframes[1].R: not a rotation"),
            std::string::npos);
}

TEST(CameraPath, BadFilesNameTheFileAndTheField) {
  test::TempDir d;
  const auto path = d.path() / "path.json";
  const auto message = [&](const json& j) {
    write_file_atomic(path, j.dump());
    return error_of([&] { read_camera_path(path); });
  };
  const json good = to_json(four_keys());
  auto with = [&](std::size_t k, const char* field, json v) {
    json j = good;
    j["keyframes"][k][field] = std::move(v);
    return j;
  };
  const std::string f = path.string() + ": ";
  EXPECT_EQ(message(with(2, "R", {1, 0, 0})), f + "keyframes[2].R: needs 9 numbers");
  EXPECT_EQ(message(with(0, "t", {0, "x", 0})), f + "keyframes[0].t: needs 3 numbers");
  EXPECT_EQ(message(with(1, "time", "soon")), f + "keyframes[1].time: needs a number, not \"soon\"");
  EXPECT_EQ(message(with(0, "time", -1)).rfind(f + "keyframes[0].time: -1 is not a finite time >= 0", 0), 0u);
  EXPECT_EQ(message(with(2, "time", 1.0)).rfind(f + "keyframes[2].time: 1 is not after keyframes[1]'s 1", 0), 0u);
  EXPECT_EQ(message(with(1, "fx", 0)).rfind(f + "keyframes[1].fx:", 0), 0u);
  EXPECT_EQ(message(with(1, "width", 0)).rfind(f + "keyframes[1].width: needs a positive integer", 0), 0u);
  EXPECT_EQ(message(with(1, "width", 12.5)).rfind(f + "keyframes[1].width:", 0), 0u);
  json no_cy = good;
  no_cy["keyframes"][3].erase("cy");
  EXPECT_EQ(message(no_cy), f + "keyframes[3].cy: missing");
  EXPECT_EQ(message(json{{"ibrflow_camera_path", 1}, {"keyframes", json::array()}}).rfind(f + "keyframes:", 0), 0u);
  EXPECT_EQ(message(json{{"ibrflow_camera_path", 2}, {"keyframes", good["keyframes"]}})
                .rfind(f + "ibrflow_camera_path: version 2", 0),
            0u);
  EXPECT_EQ(message(json{{"cameras", 1}}).rfind(f + "not a camera path", 0), 0u);
  std::ofstream(path) << "{\"ibrflow_camera_path\": 1, ";  // truncated
  EXPECT_NE(error_of([&] { read_camera_path(path); }).find(path.string()), std::string::npos);
  EXPECT_NE(error_of([&] { read_camera_path(d.path() / "missing.json"); }).find("missing.json"), std::string::npos);
}

TEST(CameraPath, ProgrammaticPathsAreCheckedToo) {
  CameraPath empty;
  EXPECT_NE(error_of([&] { sample_path(empty, 0); }).find("keyframes: none"), std::string::npos);
  CameraPath p = four_keys();
  p.keys[2].time = std::nan("");
  EXPECT_NE(error_of([&] { sample_path(p, 0); }).find("keyframes[2].time"), std::string::npos);
  p = four_keys();
  p.keys[1].camera.R[0] = 1.1;
  EXPECT_NE(error_of([&] { path_frames(p, 10); }).find("keyframes[1].R: not a rotation"), std::string::npos);
}
