#include "surface.h"

#include "ibrflow/mesh_semiconvex/hull.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace ibrflow::mesh_semiconvex {

namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("semiconvex hull: " + what); }

std::string coords(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// Thinner than this (a fraction of the model size) counts as flat: a hull
// of it would be a sliver whose remeshing and normals mean nothing.
constexpr double kFlat = 1e-6;

// Whether the points span 3D: the farthest point from the first, the
// farthest from that line, the farthest from that plane.
void require_volume(const std::vector<Eigen::Vector3d>& p) {
  if (p.size() < 4) bad("a hull needs 4 vertices not in one plane; the faces use " + std::to_string(p.size()));
  const auto farthest = [&](const auto& dist) {
    std::size_t best = 0;
    double d = -1;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (const double x = dist(p[i]); x > d) d = x, best = i;
    return std::make_pair(best, d);
  };
  const Eigen::Vector3d a = p[0];
  const auto [ib, dab] = farthest([&](const Eigen::Vector3d& q) { return (q - a).norm(); });
  if (dab <= 0) bad("all vertices the faces use are at one point " + coords(a));
  const Eigen::Vector3d u = (p[ib] - a) / dab;
  const auto [ic, dc] = farthest([&](const Eigen::Vector3d& q) { return (q - a).cross(u).norm(); });
  if (dc <= kFlat * dab) bad("all vertices lie on one line: a hull needs 4 vertices not in one plane");
  const Eigen::Vector3d n = (p[ib] - a).cross(p[ic] - a).normalized();
  const auto [id, dd] = farthest([&](const Eigen::Vector3d& q) { return std::abs((q - a).dot(n)); });
  (void)id;
  if (dd <= kFlat * dab)
    bad("all vertices lie in one plane (within " + std::to_string(dd) + "): a hull needs 4 vertices not in one plane");
}

}  // namespace

detail::Normalised detail::normalise(const data::TriMesh& m) {
  if (m.vertices.empty()) bad("the mesh has no vertices");
  if (m.faces.empty()) bad("the mesh has no faces");
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (!m.vertices[i].allFinite()) bad("vertex " + std::to_string(i) + " is not finite " + coords(m.vertices[i]));
  const auto nv = static_cast<int>(m.vertices.size());
  std::vector<char> used(m.vertices.size(), 0);
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = m.faces[f][k];
      if (i < 0 || i >= nv)
        bad("face " + std::to_string(f) + " names vertex " + std::to_string(i) + " of " + std::to_string(nv));
      used[static_cast<std::size_t>(i)] = 1;
    }
  Normalised n;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (used[i]) lo = lo.cwiseMin(m.vertices[i]), hi = hi.cwiseMax(m.vertices[i]);
  n.centre = 0.5 * (lo + hi);
  n.size = (hi - lo).norm();
  if (!std::isfinite(n.size)) bad("the mesh's extent overflows a double (coordinates near 1e308)");
  if (!(n.size > 0)) bad("the mesh has zero area: its faces use one point");
  n.vertices.reserve(m.vertices.size());
  for (const auto& v : m.vertices) n.vertices.push_back((v - n.centre) / n.size);
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (used[i]) n.points.push_back(n.vertices[i]);
  // Degenerate faces are dropped, not refused: soups have them, and they
  // neither hold samples nor bound anything.
  for (const auto& f : m.faces) {
    const Eigen::Vector3d& a = n.vertices[static_cast<std::size_t>(f[0])];
    const double area =
        0.5 *
        (n.vertices[static_cast<std::size_t>(f[1])] - a).cross(n.vertices[static_cast<std::size_t>(f[2])] - a).norm();
    if (area > 0 && std::isfinite(area)) n.faces.push_back(f), n.area += area;
  }
  if (n.faces.empty() || !(n.area > 0))
    bad("the mesh has zero area: all " + std::to_string(m.faces.size()) + " faces are degenerate");
  require_volume(n.points);
  return n;
}

std::vector<Eigen::Vector3d> detail::sample_surface(const Normalised& n, int count, std::uint32_t seed) {
  std::vector<double> cumulative;
  cumulative.reserve(n.faces.size());
  double total = 0;
  const auto vertex = [&](const Eigen::Vector3i& f, int k) -> const Eigen::Vector3d& {
    return n.vertices[static_cast<std::size_t>(f[k])];
  };
  for (const auto& f : n.faces) {
    total += 0.5 * (vertex(f, 1) - vertex(f, 0)).cross(vertex(f, 2) - vertex(f, 0)).norm();
    cumulative.push_back(total);
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(std::max(count, 0)));
  for (int i = 0; i < count; ++i) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u(rng) * total);
    const auto& f = n.faces[std::min(static_cast<std::size_t>(it - cumulative.begin()), n.faces.size() - 1)];
    const double s = std::sqrt(u(rng)), r2 = u(rng);
    out.push_back((1 - s) * vertex(f, 0) + s * (1 - r2) * vertex(f, 1) + s * r2 * vertex(f, 2));
  }
  return out;
}

detail::Topology detail::topology(const data::TriMesh& m) {
  std::map<std::pair<int, int>, int> edges;
  std::vector<std::vector<std::pair<int, int>>> link(m.vertices.size());  // per vertex, its faces' opposite edges
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
      link[static_cast<std::size_t>(a)].emplace_back(b, c);
    }
  Topology t;
  t.closed = true;
  t.manifold = true;
  for (const auto& [e, count] : edges) {
    t.closed = t.closed && count != 1;
    t.manifold = t.manifold && count == 2;
  }
  int used = 0;
  for (const auto& l : link) {
    if (l.empty()) continue;
    ++used;
    // One fan: following each face's opposite edge (b -> c) from the first
    // returns to it after visiting every face.
    std::map<int, int> next;
    for (const auto& [b, c] : l) t.manifold = next.emplace(b, c).second && t.manifold;
    int at = l[0].first;
    std::size_t steps = 0;
    do {
      const auto it = next.find(at);
      if (it == next.end()) break;
      at = it->second;
      ++steps;
    } while (at != l[0].first && steps <= l.size());
    t.manifold = t.manifold && at == l[0].first && steps == l.size();
  }
  t.euler = used - static_cast<int>(edges.size()) + static_cast<int>(m.faces.size());
  return t;
}

json stats_json(const SemiconvexStats& s) {
  return {{"vertices", s.vertices},
          {"faces", s.faces},
          {"closed", s.closed},
          {"manifold", s.manifold},
          {"euler", s.euler},
          {"self_intersects", s.self_intersects},
          {"mean_distance", s.mean_distance},
          {"max_distance", s.max_distance},
          {"model_size", s.model_size},
          {"edge_length", s.edge_length},
          {"rounds", s.rounds},
          {"vertices_held", s.vertices_held},
          {"steps_rejected", s.steps_rejected},
          {"seconds", s.seconds},
          {"notes", s.notes}};
}

}  // namespace ibrflow::mesh_semiconvex
