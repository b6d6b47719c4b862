// Scene -> COLMAP and Bundler models (NeRF is written in nerf.cpp).
#include "ibrflow/scene_import/export.h"

#include "util.h"

#include <Eigen/Geometry>

#include <cmath>

namespace ibrflow::scene_import {

using namespace detail;

data::Scene to_user_frame(data::Scene s) {
  const data::Similarity& f = s.to_internal;
  if (!(f.scale > 0) || !std::isfinite(f.scale))
    throw DataError("scene '" + s.source + "': to_internal has a non-positive scale");
  data::Similarity inv;
  inv.scale = 1.0 / f.scale;
  inv.R = f.R.transpose();
  inv.t = -inv.scale * (inv.R * f.t);
  data::transform_scene(s, inv);
  s.to_internal = data::Similarity{};  // exactly the identity, not its rounded composition
  return s;
}

ColmapModel colmap_from_scene(const data::Scene& s) {
  ColmapModel m;
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const auto& c = s.cameras[i];
    const int id = static_cast<int>(i + 1);
    m.cameras.push_back({id,
                         "PINHOLE",
                         static_cast<std::uint64_t>(c.width),
                         static_cast<std::uint64_t>(c.height),
                         {c.fx, c.fy, c.cx, c.cy},
                         i + 1});
    Eigen::Quaterniond q(c.R);
    if (q.w() < 0) q.coeffs() *= -1;  // one of the two equal quaternions, as COLMAP keeps it
    ColmapImage im;
    im.id = id;
    im.q = {q.w(), q.x(), q.y(), q.z()};
    im.t = c.t;
    im.camera_id = id;
    im.name = c.name;
    im.line = i + 1;
    m.images.push_back(std::move(im));
  }
  for (std::size_t j = 0; j < s.points.size(); ++j) {
    const auto& p = s.points[j];
    ColmapPoint3D cp;
    cp.id = j + 1;
    cp.X = p.X;
    cp.rgb = p.rgb;
    cp.error = p.error;
    cp.line = j + 1;
    for (const auto& o : p.track) {
      if (o.view < 0 || static_cast<std::size_t>(o.view) >= m.images.size())
        throw DataError("colmap_from_scene: point " + std::to_string(j) + " refers to unknown view " +
                        std::to_string(o.view));
      auto& pts = m.images[static_cast<std::size_t>(o.view)].points2d;
      cp.track.push_back({o.view + 1, static_cast<int>(pts.size())});
      pts.push_back({o.xy.x(), o.xy.y(), static_cast<std::int64_t>(cp.id)});
    }
    m.points.push_back(std::move(cp));
  }
  return m;
}

BundlerModel bundler_from_scene(const data::Scene& s) {
  BundlerModel m;
  const Eigen::Matrix3d D = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const auto& c = s.cameras[i];
    const std::string cam = "camera " + std::to_string(i) + " ('" + c.name + "')";
    if (std::abs(c.fx - c.fy) > 1e-9 * std::abs(c.fx))
      throw DataError(cam + ": fx " + num17(c.fx) + " != fy " + num17(c.fy) + "; Bundler has one focal length");
    if (std::abs(c.cx - 0.5 * c.width) > 1e-6 || std::abs(c.cy - 0.5 * c.height) > 1e-6)
      throw DataError(cam + ": principal point (" + num17(c.cx) + ", " + num17(c.cy) +
                      ") is not the image centre; Bundler cannot say otherwise");
    m.cameras.push_back({c.fx, 0, 0, D * c.R, D * c.t, 0});
    m.images.push_back(c.name);
  }
  std::vector<int> keys(s.cameras.size(), 0);
  for (const auto& p : s.points) {
    BundlerPoint bp;
    bp.X = p.X;
    bp.rgb = p.rgb;
    for (const auto& o : p.track) {
      if (o.view < 0 || static_cast<std::size_t>(o.view) >= s.cameras.size())
        throw DataError("bundler_from_scene: a point refers to unknown view " + std::to_string(o.view));
      const auto& c = s.cameras[static_cast<std::size_t>(o.view)];
      bp.views.push_back({o.view, keys[static_cast<std::size_t>(o.view)]++, o.xy.x() - c.cx, c.cy - o.xy.y()});
    }
    m.points.push_back(std::move(bp));
  }
  return m;
}

void export_colmap_text(const data::Scene& s, const fs::path& dir, bool user_frame) {
  write_colmap_text(colmap_from_scene(user_frame ? to_user_frame(s) : s), dir);
}

void export_colmap_binary(const data::Scene& s, const fs::path& dir, bool user_frame) {
  write_colmap_binary(colmap_from_scene(user_frame ? to_user_frame(s) : s), dir);
}

void export_bundler(const data::Scene& s, const fs::path& dir, bool user_frame) {
  write_bundler(bundler_from_scene(user_frame ? to_user_frame(s) : s), dir);
}

}  // namespace ibrflow::scene_import
