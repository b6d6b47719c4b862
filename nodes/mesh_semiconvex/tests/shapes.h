// Test shapes as the CAD soups the hull is for (every face its own vertex
// copies, holes, interior parts), and checks of a result that do not trust
// the library's own stats.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

namespace ibrflow::mesh_semiconvex::shapes {

using Eigen::Vector3d;

struct Box {
  Vector3d lo, hi;
  // Signed distance to the box surface (negative inside).
  double sdf(const Vector3d& p) const {
    const Vector3d q = (p - 0.5 * (lo + hi)).cwiseAbs() - 0.5 * (hi - lo);
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
  double volume() const { return (hi - lo).prod(); }
};

// Adds quad a b c d (two triangles) with its own four vertices.
inline void add_quad(data::TriMesh& m, const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d) {
  const int i = static_cast<int>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), {a, b, c, d});
  m.faces.emplace_back(i, i + 1, i + 2);
  m.faces.emplace_back(i, i + 2, i + 3);
}

// The six sides of `b` as a soup; `skip_top` leaves the +z side open.
inline void add_box(data::TriMesh& m, const Box& b, bool skip_top = false) {
  const auto c = [&](int x, int y, int z) {
    return Vector3d(x ? b.hi.x() : b.lo.x(), y ? b.hi.y() : b.lo.y(), z ? b.hi.z() : b.lo.z());
  };
  add_quad(m, c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0));
  if (!skip_top) add_quad(m, c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1));
  add_quad(m, c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1));
  add_quad(m, c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0));
  add_quad(m, c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0));
  add_quad(m, c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1));
}

// A car-like soup: a low body, a tall cabin on it (the concavities of
// bonnet and boot), and a seat floating inside the body.
struct CarShape {
  Box body{{0, 0, 0}, {4, 1.8, 0.6}};
  Box cabin{{1.2, 0.3, 0.6}, {2.8, 1.5, 1.5}};
  Box seat{{1.5, 0.6, 0.15}, {2.5, 1.2, 0.45}};
  // The convex hull of body and cabin: the body, then cross-sections
  // interpolating the body's top and the cabin's top rectangles.
  double convex_volume() const {
    const Vector3d b = body.hi - body.lo, c = cabin.hi - cabin.lo;
    return body.volume() + c.z() * (b.x() * b.y() / 3 + (b.x() * c.y() + c.x() * b.y()) / 6 + c.x() * c.y() / 3);
  }
  double union_volume() const { return body.volume() + cabin.volume(); }
  data::TriMesh mesh() const {
    data::TriMesh m;
    add_box(m, body);
    add_box(m, cabin);
    add_box(m, seat);
    return m;
  }
};

struct Checked {
  int components = 0;
  int boundary_edges = 0, non_manifold_edges = 0;
  int euler = 0;
  double volume = 0;
};

// Edges counted per face, components by shared vertices, the volume by the
// divergence theorem (positive for outward faces).
inline Checked check_mesh(const data::TriMesh& m) {
  Checked c;
  std::map<std::pair<int, int>, int> edges;
  std::vector<int> parent(m.vertices.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  const auto root = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)];
    return i;
  };
  std::vector<char> used(m.vertices.size(), 0);
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
      parent[static_cast<std::size_t>(root(a))] = root(b);
      used[static_cast<std::size_t>(a)] = 1;
    }
    const Vector3d& p = m.vertices[static_cast<std::size_t>(f[0])];
    c.volume += p.dot(m.vertices[static_cast<std::size_t>(f[1])].cross(m.vertices[static_cast<std::size_t>(f[2])])) / 6;
  }
  int nv = 0;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) ++nv, c.components += root(static_cast<int>(i)) == static_cast<int>(i);
  for (const auto& [e, n] : edges) {
    c.boundary_edges += n == 1;
    c.non_manifold_edges += n > 2;
  }
  c.euler = nv - static_cast<int>(edges.size()) + static_cast<int>(m.faces.size());
  return c;
}

}  // namespace ibrflow::mesh_semiconvex::shapes
