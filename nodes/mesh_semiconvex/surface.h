// What the semi-convex hull needs of its input and output that is plain
// geometry (no CGAL, so these compile fast and tests reach them through
// hull.h): the checked, normalised input, its surface samples and the
// topology of a triangle list.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace ibrflow::mesh_semiconvex::detail {

// The input centred on its bounding box and scaled to a unit diagonal: the
// reference's step and edge lengths assume unit-sized models (Güney &
// Geiger 2015), and inflation scales about the origin.
struct Normalised {
  std::vector<Eigen::Vector3d> vertices;  // every input vertex, normalised
  std::vector<Eigen::Vector3i> faces;     // the faces with area
  std::vector<Eigen::Vector3d> points;    // the vertices some face uses (the convex hull's input)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double size = 1;  // bounding-box diagonal, input units
  double area = 0;  // normalised
  Eigen::Vector3d to_input(const Eigen::Vector3d& p) const { return centre + size * p; }
};

// Throws std::invalid_argument saying what is wrong (see semiconvex_hull).
Normalised normalise(const data::TriMesh& m);

// `count` points, area-weighted: a face with probability ∝ area, then
// barycentrics (1 - √r1, √r1 (1 - r2), √r1 r2), uniform on the triangle.
std::vector<Eigen::Vector3d> sample_surface(const Normalised& n, int count, std::uint32_t seed);

struct Topology {
  bool closed = false;    // no edge in one face only
  bool manifold = false;  // every edge in exactly two faces, every vertex's faces one fan
  int euler = 0;          // V - E + F over the vertices faces use
};
Topology topology(const data::TriMesh& m);

}  // namespace ibrflow::mesh_semiconvex::detail
