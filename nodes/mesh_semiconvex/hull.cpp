// The semi-convex hull with CGAL (the only file of the family that includes
// it: CGAL's headers cost tens of seconds per translation unit).
#include "ibrflow/mesh_semiconvex/hull.h"

#include "surface.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_filter.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Constrained_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

namespace ibrflow::mesh_semiconvex {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vector = K::Vector_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Vertex = Mesh::Vertex_index;
namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;
using Search = CGAL::Orthogonal_k_neighbor_search<CGAL::Search_traits_3<K>>;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<K::Triangle_3>::const_iterator>;
using Aabb = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

Point point(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

// What ARAP and the result need: closed, and not crossing itself.
bool sound(const Mesh& m) { return m.number_of_faces() >= 4 && CGAL::is_closed(m) && !PMP::does_self_intersect(m); }

double mean_edge(const Mesh& m) {
  double sum = 0;
  for (auto e : m.edges()) sum += std::sqrt(CGAL::squared_distance(m.point(m.vertex(e, 0)), m.point(m.vertex(e, 1))));
  return m.number_of_edges() ? sum / static_cast<double>(m.number_of_edges()) : 0;
}

void remesh(Mesh& m, double edge) {
  PMP::isotropic_remeshing(faces(m), edge, m, PMP::parameters::number_of_iterations(3).protect_constraints(false));
  m.collect_garbage();
}

// Garland-Heckbert (plane quadrics, as the reference's QSlim) to about
// `faces`, never collapsing the edges `keep` marks nor moving their
// vertices; the normal-change filter refuses collapses that fold a face
// over, the main way a collapse makes a wrap cross itself.
void simplify(Mesh& m, int faces, const std::function<bool(Mesh::Edge_index)>& keep = {}) {
  if (static_cast<int>(m.number_of_faces()) <= faces) return;
  // A closed triangle mesh has E = 3F/2: stop at the first count not above it.
  SMS::Count_stop_predicate<Mesh> stop(static_cast<std::size_t>(3 * faces / 2 + 1));
  SMS::GarlandHeckbert_plane_policies<Mesh, K> gh(m);
  auto constrained = m.add_property_map<Mesh::Edge_index, bool>("e:semiconvex_keep", false).first;
  if (keep)
    for (auto e : m.edges()) constrained[e] = keep(e);
  using Placement =
      SMS::Constrained_placement<std::remove_cvref_t<decltype(gh.get_placement())>, decltype(constrained)>;
  SMS::edge_collapse(m, stop,
                     CGAL::parameters::get_cost(gh.get_cost())
                         .get_placement(Placement(constrained, gh.get_placement()))
                         .edge_is_constrained_map(constrained)
                         .filter(SMS::Bounded_normal_change_filter<>()));
  m.remove_property_map(constrained);
  m.collect_garbage();
}

// A vertex of each face where `m` crosses itself.
std::vector<Point> crossings(const Mesh& m) {
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(faces(m), m, std::back_inserter(pairs));
  std::vector<Point> at;
  for (const auto& [f0, f1] : pairs)
    for (const auto f : {f0, f1}) at.push_back(m.point(m.target(m.halfedge(f))));
  return at;
}

bool near_any(const Mesh& m, Mesh::Face_index f, const std::vector<Point>& at, double radius) {
  for (Vertex v : vertices_around_face(m.halfedge(f), m))
    for (const Point& p : at)
      if (CGAL::squared_distance(m.point(v), p) < radius * radius) return true;
  return false;
}

std::vector<Point> points_of(const Mesh& m) {
  std::vector<Point> p;
  p.reserve(m.number_of_vertices());
  for (Vertex v : m.vertices()) p.push_back(m.point(v));
  return p;
}
void set_points(Mesh& m, const std::vector<Point>& p) {
  for (Vertex v : m.vertices()) m.point(v) = p[v.idx()];
}

// The same mesh with its vertices in lexicographic order and its faces
// sorted: convex_hull_3 emits its vertices in an order that follows heap
// addresses, and every later stage depends on the order, so without this
// the same model could wrap differently from run to run (and cache key).
Mesh canonical(const Mesh& m) {
  std::vector<Vertex> order(m.vertices().begin(), m.vertices().end());
  std::sort(order.begin(), order.end(), [&](Vertex a, Vertex b) { return m.point(a) < m.point(b); });
  std::vector<std::size_t> index(m.number_of_vertices());
  Mesh out;
  for (std::size_t i = 0; i < order.size(); ++i) index[order[i].idx()] = i, out.add_vertex(m.point(order[i]));
  std::vector<std::array<std::size_t, 3>> faces;
  for (auto f : m.faces()) {
    std::array<std::size_t, 3> t{};
    int k = 0;
    for (Vertex v : vertices_around_face(m.halfedge(f), m))
      t[static_cast<std::size_t>(std::min(k++, 2))] = index[v.idx()];
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    faces.push_back(t);
  }
  std::sort(faces.begin(), faces.end());
  for (const auto& t : faces)
    out.add_face(Vertex(static_cast<Mesh::size_type>(t[0])), Vertex(static_cast<Mesh::size_type>(t[1])),
                 Vertex(static_cast<Mesh::size_type>(t[2])));
  return out;
}

class Wrap {
 public:
  Wrap(const detail::Normalised& in, const SemiconvexOptions& o, const Progress& progress, SemiconvexStats& stats)
      : in_(in), o_(o), progress_(progress), stats_(stats) {
    total_ = 3.0 + static_cast<double>(o.inflation.size()) * std::max(o.iterations, 0);
  }

  Mesh run() {
    const std::vector<Eigen::Vector3d> samples = detail::sample_surface(in_, o_.samples, o_.seed);
    std::vector<Point> sample_points;
    sample_points.reserve(samples.size());
    for (const auto& s : samples) sample_points.push_back(point(s));
    tree_.insert(sample_points.begin(), sample_points.end());
    tree_.build();
    tick("surface sampled");

    // Coplanar vertices (a flat floor) leave the hull's triangulation to
    // convex_hull_3's internal order, which follows heap addresses: a
    // jitter far below any modelled detail puts them in general position,
    // so the hull, and all after it, is the same in every run.
    std::vector<Point> vertices;
    std::mt19937 rng(o_.seed);
    std::uniform_real_distribution<double> jitter(-1e-9, 1e-9);
    for (const auto& p : in_.points)
      vertices.push_back(point(p + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng))));
    Mesh hull;
    CGAL::convex_hull_3(vertices.begin(), vertices.end(), hull);
    convex_ = canonical(hull);
    if (!sound(convex_)) throw std::logic_error("semiconvex hull: the convex hull is not a closed sound mesh");
    Mesh m = uniform_hull();
    tick("uniform hull");
    for (std::size_t r = 0; r < o_.inflation.size(); ++r) round(m, o_.inflation[r], static_cast<int>(r));
    Mesh out = simplified(m);
    tick("simplified");
    return out;
  }

  const Mesh& convex() const { return convex_; }

  // The final simplification. Where it makes the wrap cross itself, the
  // edges near the crossings are kept, in a growing radius; at last, the
  // unsimplified wrap.
  Mesh simplified(const Mesh& m) {
    Mesh s = m;
    simplify(s, o_.final_faces);
    for (double radius = 3 * l_; radius < 25 * l_; radius *= 2) {
      std::vector<Point> at = crossings(s);
      if (at.empty()) break;
      s = m;
      simplify(s, o_.final_faces, [&](Mesh::Edge_index e) {
        for (const Point& p : at)
          for (int k = 0; k < 2; ++k)
            if (CGAL::squared_distance(s.point(s.vertex(e, k)), p) < radius * radius) return true;
        return false;
      });
    }
    if (sound(s)) return s;
    note("every simplification crossed itself; kept the unsimplified wrap");
    return m;
  }

 private:
  void tick(const std::string& msg) {
    done_ += 1;
    if (progress_) progress_(std::min(1.0, done_ / total_), msg);
  }
  void note(std::string s) { stats_.notes.push_back(std::move(s)); }

  // The edge length that gives about remesh_vertices vertices on `m`: from
  // its area (a closed genus-0 mesh has 2V - 4 faces), times how far the
  // first remesh's count was off.
  double edge_for(const Mesh& m) const {
    const double faces = std::max(4.0, 2.0 * o_.remesh_vertices - 4);
    return calibration_ * std::sqrt(4 * PMP::area(m) / (std::sqrt(3.0) * faces));
  }

  // The convex hull made uniform, as the reference does with its remesher:
  // its own triangles are slivers that a descent cannot move sensibly.
  Mesh uniform_hull() {
    Mesh m = convex_;
    // The reference first reduces the hull to 100 faces, which drops the
    // slivers of near-coplanar vertices before remeshing.
    if (Mesh coarse = m; m.number_of_faces() > 100) {
      simplify(coarse, 100);
      if (sound(coarse)) m = std::move(coarse);
    }
    Mesh uniform = m;
    remesh(uniform, edge_for(uniform));
    const double got = static_cast<double>(uniform.number_of_vertices());
    if (got > 0) calibration_ = std::clamp(std::sqrt(got / std::max(4, o_.remesh_vertices)), 0.25, 4.0);
    remesh(uniform, edge_for(m));
    if (sound(uniform)) {
      m = std::move(uniform);
    } else {
      note("the remeshed convex hull crossed itself; started from the convex hull");
    }
    l_ = o_.edge_factor * mean_edge(m);
    stats_.edge_length = l_ * in_.size;
    return m;
  }

  // One step of -γ ∇E over the vertices farther than the stop distance
  // from their nearest sample and not held (the reference moves all;
  // stopping them keeps the wrap off the samples' noise and ends the
  // descent once it is there). False when no vertex moves.
  bool descend(Mesh& m, double gamma, const std::vector<char>& held) const {
    const double l2 = l_ * l_, stop = o_.stop_distance * l_;
    std::vector<Vector> g(m.number_of_vertices(), CGAL::NULL_VECTOR);
    std::vector<char> moving(m.number_of_vertices(), 0);
    bool any = false;
    for (Vertex v : m.vertices()) {
      if (held[v.idx()]) continue;
      Search nearest(tree_, m.point(v), 1);
      if (nearest.begin() == nearest.end()) continue;
      const auto& [sample, d2] = *nearest.begin();
      if (!(d2 >= stop * stop)) continue;
      moving[v.idx()] = 1;
      any = true;
      g[v.idx()] = 2 * o_.weight * (m.point(v) - sample);
    }
    if (!any) return false;
    for (auto e : m.edges()) {
      const Vertex a = m.vertex(e, 0), b = m.vertex(e, 1);
      const Vector d = m.point(a) - m.point(b);
      // The reference sums over each face's edges: every edge twice.
      const Vector f = 8 * (d.squared_length() - l2) * d;
      g[a.idx()] = g[a.idx()] + f;
      g[b.idx()] = g[b.idx()] - f;
    }
    for (Vertex v : m.vertices()) {
      const Vector s = gamma * g[v.idx()];
      if (moving[v.idx()] && std::isfinite(s.squared_length())) m.point(v) = m.point(v) - s;
    }
    return true;
  }

  // Where a step made the wrap cross itself (two sheets pulled into one
  // gap, a fold round a thin part), the vertices of the crossing faces go
  // back and are held for the rest of the round: a step of zero there, the
  // full step elsewhere (Güney & Geiger's descent has no such guard).
  // False when a few passes leave crossings.
  bool hold_crossings(Mesh& m, const std::vector<Point>& before, std::vector<char>& held) {
    for (int pass = 0; pass < 4; ++pass) {
      std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
      PMP::self_intersections(faces(m), m, std::back_inserter(pairs));
      if (pairs.empty()) return true;
      for (const auto& [f0, f1] : pairs)
        for (const auto f : {f0, f1})
          for (Vertex v : vertices_around_face(m.halfedge(f), m))
            if (m.point(v) != before[v.idx()]) {
              m.point(v) = before[v.idx()];
              held[v.idx()] = 1;
              ++stats_.vertices_held;
            }
    }
    return !PMP::does_self_intersect(m);
  }

  // The remesh after a round. Where it makes the wrap cross itself (where
  // sheets come close: a wheel arch, round a thin part), the faces near the
  // crossings are left out of it, in a growing radius.
  bool remesh_round(Mesh& m) {
    Mesh uniform = m;
    remesh(uniform, edge_for(uniform));
    for (double radius = 3 * l_; radius < 25 * l_; radius *= 2) {
      const std::vector<Point> at = crossings(uniform);
      if (at.empty()) break;
      uniform = m;
      std::vector<Mesh::Face_index> free;
      for (auto f : m.faces())
        if (!near_any(m, f, at, radius)) free.push_back(f);
      PMP::isotropic_remeshing(free, edge_for(uniform), uniform,
                               PMP::parameters::number_of_iterations(3).protect_constraints(false));
      uniform.collect_garbage();
    }
    if (!sound(uniform)) return false;
    m = std::move(uniform);
    return true;
  }

  // Inflate about the centre, descend, remesh (Güney & Geiger 2015); `m`
  // is left as the last state that was sound, and as it was when no step
  // of the round could be kept (an inflated wrap that never descends is
  // only farther from the model).
  void round(Mesh& m, double scale, int r) {
    const Mesh start = m;
    for (Vertex v : m.vertices()) m.point(v) = CGAL::ORIGIN + scale * (m.point(v) - CGAL::ORIGIN);
    const std::string name = "round " + std::to_string(r + 1) + " (scale " + std::to_string(scale) + ")";
    std::vector<char> held(m.number_of_vertices(), 0);
    int kept = 0, it = 0;
    bool there = false;  // every vertex within the stop distance
    for (; it < o_.iterations; ++it) {
      const std::vector<Point> before = points_of(m);
      there = !descend(m, o_.step, held);
      const bool ok = there || hold_crossings(m, before, held);
      tick(name + ": step " + std::to_string(it + 1));
      if (there) break;
      if (!ok) {
        set_points(m, before);
        ++stats_.steps_rejected;
        note(name + ": step " + std::to_string(it + 1) + " crossed the wrap over itself; the round ends there");
        break;
      }
      ++kept;
    }
    for (int skipped = it + 1; skipped < o_.iterations; ++skipped) done_ += 1;
    if (kept == 0 && !there) {
      m = start;
      note(name + ": no step kept; the round is undone");
      return;
    }
    ++stats_.rounds;
    if (!remesh_round(m)) note(name + ": the remesh crossed itself; kept the mesh before it");
  }

  const detail::Normalised& in_;
  const SemiconvexOptions& o_;
  const Progress& progress_;
  SemiconvexStats& stats_;
  Search::Tree tree_;
  Mesh convex_;
  double l_ = 0, calibration_ = 1, done_ = 0, total_ = 1;
};

data::TriMesh to_trimesh(const Mesh& m, const detail::Normalised& in) {
  data::TriMesh t;
  t.vertices.reserve(m.number_of_vertices());
  for (Vertex v : m.vertices()) t.vertices.push_back(in.to_input(eigen(m.point(v))));
  for (auto f : m.faces()) {
    Eigen::Vector3i tri;
    int k = 0;
    for (Vertex v : vertices_around_face(m.halfedge(f), m)) tri[std::min(k++, 2)] = static_cast<int>(v.idx());
    t.faces.push_back(tri);
  }
  return t;
}

void check(const SemiconvexOptions& o) {
  const auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("semiconvex hull: option " + what);
  };
  need(o.samples >= 1, "samples must be at least 1");
  need(o.remesh_vertices >= 4, "remesh_vertices must be at least 4");
  need(o.final_faces >= 4, "final_faces must be at least 4");
  need(o.iterations >= 0, "iterations must not be negative");
  for (double s : o.inflation) need(std::isfinite(s) && s > 0, "inflation scales must be positive");
  need(std::isfinite(o.step) && o.step >= 0, "step must be finite and not negative");
  need(std::isfinite(o.weight) && o.weight >= 0, "weight must be finite and not negative");
  need(std::isfinite(o.edge_factor) && o.edge_factor > 0, "edge_factor must be positive");
  need(std::isfinite(o.stop_distance) && o.stop_distance >= 0, "stop_distance must be finite and not negative");
}

}  // namespace

SemiconvexResult semiconvex_hull(const data::TriMesh& mesh, const SemiconvexOptions& o, const Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  check(o);
  const detail::Normalised in = detail::normalise(mesh);
  SemiconvexResult r;
  SemiconvexStats& s = r.stats;
  s.model_size = in.size;
  Wrap wrap(in, o, progress, s);
  Mesh hull = wrap.run();
  r.mesh = to_trimesh(hull, in);
  detail::Topology t = detail::topology(r.mesh);
  s.self_intersects = PMP::does_self_intersect(hull);
  if (!t.closed || !t.manifold || t.euler != 2 || s.self_intersects) {
    // Not expected (every stage keeps a sound mesh), but never hand on a
    // broken wrap: the convex hull is always one.
    s.notes.push_back("the wrap was not a closed 2-manifold; returned the convex hull");
    hull = wrap.convex();
    r.mesh = to_trimesh(hull, in);
    t = detail::topology(r.mesh);
    s.self_intersects = PMP::does_self_intersect(hull);
  }
  s.vertices = static_cast<int>(r.mesh.vertices.size());
  s.faces = static_cast<int>(r.mesh.faces.size());
  s.closed = t.closed;
  s.manifold = t.manifold;
  s.euler = t.euler;

  std::vector<K::Triangle_3> triangles;
  triangles.reserve(in.faces.size());
  for (const auto& f : in.faces)
    triangles.emplace_back(point(in.vertices[static_cast<std::size_t>(f[0])]),
                           point(in.vertices[static_cast<std::size_t>(f[1])]),
                           point(in.vertices[static_cast<std::size_t>(f[2])]));
  Aabb surface(triangles.begin(), triangles.end());
  surface.accelerate_distance_queries();
  double sum = 0;
  for (Vertex v : hull.vertices()) {
    const double d = std::sqrt(surface.squared_distance(hull.point(v))) * in.size;
    sum += d;
    s.max_distance = std::max(s.max_distance, d);
  }
  s.mean_distance = hull.number_of_vertices() ? sum / static_cast<double>(hull.number_of_vertices()) : 0;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace ibrflow::mesh_semiconvex
