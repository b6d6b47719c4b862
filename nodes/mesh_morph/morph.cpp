#include "ibrflow/mesh_morph/morph.h"

#include "ibrflow/pose_align/match.h"

#include <Eigen/Geometry>

#include <limits>
#include <map>

namespace ibrflow::mesh_morph {

pose_align::AlignOptions matching(const MorphOptions& o) {
  pose_align::AlignOptions a;
  a.scale = o.scale;
  a.contour_step = o.contour_step;
  a.search_px = o.search_px;
  a.angle_deg = o.angle_deg;
  a.canny_low = o.canny_low;
  a.canny_high = o.canny_high;
  a.colour_filter = false;
  a.vote = false;
  return a;
}

namespace {

Eigen::Vector3d backproject(const data::Camera& c, const Eigen::Vector2d& p, double z) {
  const Eigen::Vector3d xc((p.x() - c.cx) / c.fx * z, (p.y() - c.cy) / c.fy * z, z);
  return c.R.transpose() * (xc - c.t);
}

int nearest_vertex(const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& x) {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (const double d = (v[i] - x).squaredNorm(); d < bd) bd = d, best = static_cast<int>(i);
  return best;
}

}  // namespace

MorphResult morph_object(const data::TriMesh& hull, const Eigen::Matrix4d& model_to_world, double length,
                         const std::vector<const pose_align::ViewImage*>& views, const MorphOptions& o,
                         const std::function<void()>& check_cancel) {
  MorphResult res;
  if (hull.vertices.empty() || hull.faces.empty()) {
    res.note = "the hull is empty";
    return res;
  }
  if (!(length > 0) || !model_to_world.allFinite()) {
    res.note = "the pose or the car length is degenerate";
    return res;
  }
  const data::TriMesh rest{pose_align::transformed(hull.vertices, model_to_world), hull.faces};
  res.mesh = rest;
  const pose_align::AlignOptions a = matching(o);
  const double reach = o.max_move * length;
  std::map<int, Eigen::Vector3d> targets;  // vertex -> target, newest round wins
  for (int round = 0; round < o.rounds; ++round) {
    if (check_cancel) check_cancel();
    std::map<int, std::pair<Eigen::Vector3d, int>> moves;  // vertex -> summed displacement, count
    int matches = 0;
    for (std::size_t vi = 0; vi < views.size(); ++vi) {
      const pose_align::ViewState st = pose_align::view_state(*views[vi], res.mesh.vertices, res.mesh.faces, a);
      const data::Camera& c = views[vi]->camera;
      for (const auto& m : pose_align::match_view(st, static_cast<int>(vi), a)) {
        const int k = nearest_vertex(res.mesh.vertices, m.X);
        if (k < 0) continue;
        const double z = c.to_camera(res.mesh.vertices[static_cast<std::size_t>(k)]).z();
        if (!(z > 0)) continue;
        const Eigen::Vector3d d = backproject(c, m.target, z) - backproject(c, m.source, z);
        if (!d.allFinite() || d.norm() > reach) continue;
        auto& e = moves[k];
        if (e.second == 0) e.first.setZero();
        e.first += d;
        ++e.second;
        ++matches;
      }
    }
    if (moves.empty()) {
      if (round == 0) res.note = "no silhouette point found an edge in any view";
      break;
    }
    for (const auto& [k, e] : moves) targets[k] = res.mesh.vertices[static_cast<std::size_t>(k)] + e.first / e.second;
    std::vector<ArapConstraint> cs;
    for (const auto& [k, t] : targets) cs.push_back({k, t, 1.0});
    ArapOptions ao;
    ao.iterations = o.arap_iterations;
    ao.stiffness = o.stiffness;
    const ArapResult r = arap_deform(rest, cs, ao);
    res.mesh.vertices = r.vertices;
    res.ok = true;
    res.rounds = round + 1;
    res.matches = matches;
    res.constrained = static_cast<int>(moves.size());
  }
  double sum = 0;
  for (std::size_t i = 0; i < rest.vertices.size(); ++i) {
    const double d = (res.mesh.vertices[i] - rest.vertices[i]).norm();
    sum += d;
    res.max_move = std::max(res.max_move, d);
  }
  res.mean_move = sum / static_cast<double>(rest.vertices.size());
  return res;
}

}  // namespace ibrflow::mesh_morph
