#include "ibrflow/view/camera_path.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/json_io.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ibrflow::view {
namespace {

using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Vec3 = Eigen::Vector3d;

// Below this, R is taken as a rotation (numerical drift of composed
// rotations; it admits every camera data::check_scene admits, whose
// Frobenius test bounds the largest entry by 1e-6 sqrt(3)); between it and
// kRepairTolerance a file's R is round-off of a printed rotation and is
// re-orthonormalised; beyond, refused.
constexpr double kRotationTolerance = 2e-6;
constexpr double kRepairTolerance = 1e-3;

RowMajor3 rotation_of(const ViewCamera& c) { return Eigen::Map<const RowMajor3>(c.R.data()); }
double orthonormality_error(const RowMajor3& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

Vec3 centre_of(const ViewCamera& c) {
  const auto C = c.centre();
  return {C[0], C[1], C[2]};
}

[[noreturn]] void fail(const std::string& source, std::size_t key, const std::string& field, const std::string& what) {
  throw std::invalid_argument(source + ": keyframes[" + std::to_string(key) + "]" + (field.empty() ? "" : "." + field) +
                              ": " + what);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

bool finite(const auto& values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

// Centripetal Catmull-Rom (alpha = 1/2; Yuksel, Schaefer and Keyser 2011:
// no cusps or self-intersections within a segment, unlike the uniform one
// when keys are unevenly spaced) from P1 (u = 0) to P2 (u = 1), in the
// Barry-Goldman pyramid form.
Vec3 centripetal(const Vec3& P0, const Vec3& P1, const Vec3& P2, const Vec3& P3, double u) {
  const auto knot = [](const Vec3& a, const Vec3& b) { return std::sqrt((b - a).norm()); };
  const double d1 = knot(P1, P2);
  if (!(d1 > 0)) return P1;  // coincident centres: the camera only turns
  // A coincident neighbour would make a zero knot interval: its segment
  // borrows this one's, which keeps the tangent along the chord.
  double d0 = knot(P0, P1), d2 = knot(P2, P3);
  if (!(d0 > 1e-9 * d1)) d0 = d1;
  if (!(d2 > 1e-9 * d1)) d2 = d1;
  const double t0 = 0, t1 = d0, t2 = d0 + d1, t3 = t2 + d2, s = t1 + u * d1;
  const Vec3 A1 = ((t1 - s) * P0 + (s - t0) * P1) / (t1 - t0);
  const Vec3 A2 = ((t2 - s) * P1 + (s - t1) * P2) / (t2 - t1);
  const Vec3 A3 = ((t3 - s) * P2 + (s - t2) * P3) / (t3 - t2);
  const Vec3 B1 = ((t2 - s) * A1 + (s - t0) * A2) / (t2 - t0);
  const Vec3 B2 = ((t3 - s) * A2 + (s - t1) * A3) / (t3 - t1);
  return ((t2 - s) * B1 + (s - t1) * B2) / (t2 - t1);
}

double lerp(double a, double b, double u) { return a + u * (b - a); }

// Field readers of the file form: shape errors here, meaning in check_camera_path.
const json& field(const json& k, const char* name, const std::string& source, std::size_t i) {
  if (!k.contains(name)) fail(source, i, name, "missing");
  return k.at(name);
}
double number(const json& k, const char* name, const std::string& source, std::size_t i) {
  const json& v = field(k, name, source, i);
  if (!v.is_number()) fail(source, i, name, "needs a number, not " + v.dump());
  return v.get<double>();
}
int integer(const json& k, const char* name, const std::string& source, std::size_t i) {
  const json& v = field(k, name, source, i);
  if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1 << 20)
    fail(source, i, name, "needs a positive integer (at most 2^20), not " + v.dump());
  return v.get<int>();
}
template <std::size_t N>
std::array<double, N> numbers(const json& k, const char* name, const std::string& source, std::size_t i) {
  const json& v = field(k, name, source, i);
  std::array<double, N> out{};
  if (!v.is_array() || v.size() != N) fail(source, i, name, "needs " + std::to_string(N) + " numbers");
  for (std::size_t j = 0; j < N; ++j) {
    if (!v[j].is_number()) fail(source, i, name, "needs " + std::to_string(N) + " numbers");
    out[j] = v[j].get<double>();
  }
  return out;
}

}  // namespace

double CameraPath::duration() const { return keys.size() < 2 ? 0.0 : keys.back().time - keys.front().time; }

void check_camera_path(const CameraPath& path, const std::string& source) {
  if (path.keys.empty()) throw std::invalid_argument(source + ": keyframes: none (a path needs at least one)");
  for (std::size_t i = 0; i < path.keys.size(); ++i) {
    const CameraKeyframe& k = path.keys[i];
    const ViewCamera& c = k.camera;
    if (!std::isfinite(k.time) || k.time < 0) fail(source, i, "time", num(k.time) + " is not a finite time >= 0");
    if (i > 0 && !(k.time > path.keys[i - 1].time))
      fail(source, i, "time",
           num(k.time) + " is not after keyframes[" + std::to_string(i - 1) + "]'s " + num(path.keys[i - 1].time) +
               " (times must increase strictly)");
    if (c.width < 1 || c.height < 1)
      fail(source, i, "width", std::to_string(c.width) + "x" + std::to_string(c.height) + " is no image size");
    if (!(std::isfinite(c.fx) && c.fx > 0)) fail(source, i, "fx", num(c.fx) + " is not a positive focal length");
    if (!(std::isfinite(c.fy) && c.fy > 0)) fail(source, i, "fy", num(c.fy) + " is not a positive focal length");
    if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) fail(source, i, "cx", "principal point not finite");
    if (!finite(c.t)) fail(source, i, "t", "not finite");
    if (!finite(c.R)) fail(source, i, "R", "not finite");
    const RowMajor3 R = rotation_of(c);
    const double err = orthonormality_error(R);
    if (err > kRotationTolerance || R.determinant() <= 0)
      fail(source, i, "R", "not a rotation (max |R^T R - I| = " + num(err) + ", det " + num(R.determinant()) + ")");
  }
}

// Rotations by slerp between the neighbouring keys, not squad: slerp is
// exactly each key's rotation at its time and never swings past either key,
// while squad's inner control quaternions overshoot when neighbouring turns
// differ a lot and so look away from where the captured views are, where an
// IBR method has nothing to show. The price is a jump in angular velocity at
// keys, unnoticeable at the ~1 s key spacing of fly-throughs.
ViewCamera sample_path(const CameraPath& path, double time) {
  check_camera_path(path);
  if (std::isnan(time)) throw std::invalid_argument("camera path: sample time is NaN");
  const auto& keys = path.keys;
  time = std::clamp(time, keys.front().time, keys.back().time);
  const auto after =
      std::upper_bound(keys.begin(), keys.end(), time, [](double t, const CameraKeyframe& k) { return t < k.time; });
  const auto i = static_cast<std::size_t>(after - keys.begin()) - 1;  // keys[i].time <= time
  if (i + 1 >= keys.size() || time == keys[i].time) return keys[i].camera;
  const ViewCamera &a = keys[i].camera, &b = keys[i + 1].camera;
  const double u = (time - keys[i].time) / (keys[i + 1].time - keys[i].time);

  const Vec3 P1 = centre_of(a), P2 = centre_of(b);
  const Vec3 P0 = i > 0 ? centre_of(keys[i - 1].camera) : Vec3(2 * P1 - P2);                // reflected: end
  const Vec3 P3 = i + 2 < keys.size() ? centre_of(keys[i + 2].camera) : Vec3(2 * P2 - P1);  // tangent = chord
  const Vec3 C = centripetal(P0, P1, P2, P3, u);
  // Eigen's slerp takes the shorter arc (it flips q when q_a . q_b < 0).
  const Eigen::Quaterniond qa(Eigen::Matrix3d(rotation_of(a))), qb(Eigen::Matrix3d(rotation_of(b)));
  const RowMajor3 R = qa.slerp(u, qb).normalized().toRotationMatrix();

  ViewCamera out;
  out.width = a.width;  // sizes do not blend: the earlier key's
  out.height = a.height;
  out.fx = lerp(a.fx, b.fx, u);
  out.fy = lerp(a.fy, b.fy, u);
  out.cx = lerp(a.cx, b.cx, u);
  out.cy = lerp(a.cy, b.cy, u);
  Eigen::Map<RowMajor3>(out.R.data()) = R;
  Eigen::Map<Vec3>(out.t.data()) = -(R * C);
  return out;
}

std::vector<double> frame_times(const CameraPath& path, double fps) {
  check_camera_path(path);
  if (!std::isfinite(fps) || fps <= 0)
    throw std::invalid_argument("camera path: fps " + num(fps) + " is not a positive frame rate");
  // The epsilon keeps a last frame that lands on the last key by round-off
  // (2 s at 24 fps is 48.000000000000007 or 47.99999999999999 frame steps).
  const double steps = std::floor(path.duration() * fps + 1e-9);
  if (steps + 1 > static_cast<double>(kMaxFrames))
    throw std::invalid_argument("camera path: " + num(path.duration()) + " s at " + num(fps) + " fps is more than " +
                                std::to_string(kMaxFrames) + " frames");
  std::vector<double> t(static_cast<std::size_t>(steps) + 1);
  for (std::size_t i = 0; i < t.size(); ++i)
    t[i] = std::min(path.keys.front().time + static_cast<double>(i) / fps, path.keys.back().time);
  return t;
}

std::vector<ViewCamera> path_frames(const CameraPath& path, double fps) {
  std::vector<ViewCamera> out;
  for (double t : frame_times(path, fps)) out.push_back(sample_path(path, t));
  return out;
}

json to_json(const CameraPath& path) {
  json keys = json::array();
  for (const auto& k : path.keys) {
    const ViewCamera& c = k.camera;
    keys.push_back({{"time", k.time},
                    {"width", c.width},
                    {"height", c.height},
                    {"fx", c.fx},
                    {"fy", c.fy},
                    {"cx", c.cx},
                    {"cy", c.cy},
                    {"R", c.R},
                    {"t", c.t}});
  }
  return {{"ibrflow_camera_path", 1}, {"keyframes", std::move(keys)}};
}

CameraPath camera_path_from_json(const json& j, const std::string& source) {
  if (!j.is_object() || !j.contains("ibrflow_camera_path"))
    throw std::invalid_argument(source + ": not a camera path (no \"ibrflow_camera_path\": 1)");
  if (j.at("ibrflow_camera_path") != 1)
    throw std::invalid_argument(source + ": ibrflow_camera_path: version " + j.at("ibrflow_camera_path").dump() +
                                " is not supported (1 is)");
  if (!j.contains("keyframes") || !j.at("keyframes").is_array() || j.at("keyframes").empty())
    throw std::invalid_argument(source + ": keyframes: needs an array of at least one keyframe");
  CameraPath path;
  const json& keys = j.at("keyframes");
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const json& k = keys[i];
    if (!k.is_object()) fail(source, i, "", "needs an object");
    CameraKeyframe key;
    key.time = number(k, "time", source, i);
    ViewCamera& c = key.camera;
    c.width = integer(k, "width", source, i);
    c.height = integer(k, "height", source, i);
    c.fx = number(k, "fx", source, i);
    c.fy = number(k, "fy", source, i);
    c.cx = number(k, "cx", source, i);
    c.cy = number(k, "cy", source, i);
    c.R = numbers<9>(k, "R", source, i);
    c.t = numbers<3>(k, "t", source, i);
    // A rotation printed with a few digits is a little off: its nearest
    // rotation (polar factor U V^T) is what was meant. Rotations within
    // tolerance stay bit for bit, so files round-trip.
    const RowMajor3 R = rotation_of(c);
    const double err = orthonormality_error(R);
    if (err > kRotationTolerance && err <= kRepairTolerance && R.determinant() > 0) {
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Map<RowMajor3>(c.R.data()) = svd.matrixU() * svd.matrixV().transpose();
    }
    path.keys.push_back(key);
  }
  check_camera_path(path, source);
  return path;
}

CameraPath read_camera_path(const std::filesystem::path& file) {
  json j;
  try {
    j = read_json_file(file);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());  // already names the file
  }
  return camera_path_from_json(j, file.string());
}

void write_camera_path(const std::filesystem::path& file, const CameraPath& path) {
  check_camera_path(path, file.string());
  write_file_atomic(file, to_json(path).dump(2) + "\n");
}

}  // namespace ibrflow::view
