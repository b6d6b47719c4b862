// Names, the prepared source view and the plane geometry shared by all methods.
#include "detail.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::warp {

std::string_view to_string(Method m) {
  switch (m) {
    case Method::FPLAN:
      return "FPLAN";
    case Method::PLAN:
      return "PLAN";
    case Method::SWARP:
      return "SWARP";
  }
  return "unknown";
}

std::optional<Method> method_from_string(std::string_view s) {
  for (int i = 0; i < kMethods; ++i)
    if (to_string(static_cast<Method>(i)) == s) return static_cast<Method>(i);
  return std::nullopt;
}

std::string_view to_string(Solver s) {
  switch (s) {
    case Solver::PerFrame:
      return "per_frame";
    case Solver::Prefactored:
      return "prefactored";
  }
  return "unknown";
}

std::optional<Solver> solver_from_string(std::string_view s) {
  if (s == "per_frame") return Solver::PerFrame;
  if (s == "prefactored") return Solver::Prefactored;
  return std::nullopt;
}

namespace {

[[noreturn]] void disagree(const std::string& what) { throw std::invalid_argument("make_source_view: " + what); }

// Names may be left empty by callers that build views by hand; two given
// names that differ mean the inputs belong to different views.
void check_name(const std::string& camera, const std::string& other, const char* what) {
  if (!camera.empty() && !other.empty() && camera != other)
    disagree(std::string(what) + " is for view '" + other + "' but the camera is '" + camera + "'");
}

}  // namespace

SourceView make_source_view(const data::Camera& camera, const data::SuperpixelView& segmentation,
                            const data::DepthSampleView& samples, const data::PlaneView& planes) {
  check_name(camera.name, segmentation.name, "the segmentation");
  check_name(camera.name, samples.name, "the depth samples");
  check_name(camera.name, planes.name, "the planes");
  const int count = static_cast<int>(segmentation.superpixels.size());
  if (static_cast<int>(planes.planes.size()) != count)
    disagree("view '" + camera.name + "': " + std::to_string(planes.planes.size()) + " planes for " +
             std::to_string(count) + " superpixels");
  if (samples.superpixels != 0 && samples.superpixels != count)
    disagree("view '" + camera.name + "': the depth samples are for " + std::to_string(samples.superpixels) +
             " superpixels, the segmentation has " + std::to_string(count));

  SourceView view;
  view.camera = camera;
  view.superpixels.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const data::Superpixel& s = segmentation.superpixels[static_cast<std::size_t>(i)];
    if (s.id != i)
      disagree("view '" + camera.name + "': superpixel at index " + std::to_string(i) + " has id " +
               std::to_string(s.id) + " (ids must be 0..count-1 in order)");
    if (s.bbox.width <= 0 || s.bbox.height <= 0)
      disagree("view '" + camera.name + "': superpixel " + std::to_string(i) + " has an empty bbox");
    SuperpixelGeometry& g = view.superpixels[static_cast<std::size_t>(i)];
    g.bbox = s.bbox;
    g.plane = planes.planes[static_cast<std::size_t>(i)];
  }
  for (std::size_t k = 0; k < samples.samples.size(); ++k) {
    const data::DepthSample& d = samples.samples[k];
    if (d.superpixel < 0 || d.superpixel >= count)
      disagree("view '" + camera.name + "': depth sample " + std::to_string(k) + " has superpixel " +
               std::to_string(d.superpixel) + ", outside 0.." + std::to_string(count - 1));
    SuperpixelGeometry& g = view.superpixels[static_cast<std::size_t>(d.superpixel)];
    g.samples.push_back(d);
    if (!(d.flags & data::kSampleSynthetic)) ++g.real_samples;
  }
  return view;
}

RelativePose relative_pose(const data::Camera& source, const data::Camera& target) {
  // X_w = R_s^T (X_s - t_s), X_t = R_t X_w + t_t.
  RelativePose p;
  p.R = target.R * source.R.transpose();
  p.t = target.t - p.R * source.t;
  return p;
}

namespace detail {

double plane_distance_floor(const RelativePose& pose, double scene_scale) {
  return kMinPlaneDistance * std::max({1.0, pose.t.norm(), scene_scale});
}

std::optional<Plane> usable_plane(const Eigen::Vector3d& n, double d, double floor) {
  const double len = n.norm();
  if (!std::isfinite(len) || !std::isfinite(d) || len < 1e-12) return std::nullopt;
  const Plane p{n / len, d / len};
  if (!(std::abs(p.d) > floor)) return std::nullopt;
  return p;
}

Eigen::Vector3d pixel_ray(const data::Camera& c, const Eigen::Vector2d& px) {
  return {(px.x() - c.cx) / c.fx, (px.y() - c.cy) / c.fy, 1.0};
}

std::optional<double> ray_plane_depth(const Eigen::Vector3d& ray, const Plane& p) {
  // n.(lambda r) + d = 0; r.z = 1, so lambda is the source depth.
  const double cosine = p.n.dot(ray);
  if (!(std::abs(cosine) > kMinRayPlaneCosine * ray.norm())) return std::nullopt;
  const double lambda = -p.d / cosine;
  if (!(lambda > 0) || !std::isfinite(lambda)) return std::nullopt;
  return lambda;
}

bool in_front(const Eigen::Vector3d& xt) { return xt.z() > kMinTargetDepth * xt.norm(); }

}  // namespace detail

std::optional<Eigen::Matrix3d> plane_homography(const data::Camera& source, const data::Camera& target,
                                                const Eigen::Vector3d& n, double d) {
  const RelativePose pose = relative_pose(source, target);
  const auto plane = detail::usable_plane(n, d, detail::plane_distance_floor(pose, 0.0));
  if (!plane) return std::nullopt;
  const Eigen::Matrix3d H = target.K() * (pose.R - pose.t * plane->n.transpose() / plane->d) * source.K().inverse();
  if (!H.allFinite()) return std::nullopt;
  return H;
}

}  // namespace ibrflow::warp
