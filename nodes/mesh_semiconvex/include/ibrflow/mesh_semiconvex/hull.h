// The semi-convex hull of a CAD mesh (Güney & Geiger 2015, "Displets",
// CVPR; thesis §4.4.5): a closed 2-manifold of sphere topology that wraps
// the model tightly, so ARAP morphing gets a mesh it can deform although
// stock car meshes are soups with open windows, duplicate vertices,
// non-manifold edges and interior parts.
//
// Recipe (as the reference implementation in davidstutz/daml-shape-
// completion has it): the convex hull, remeshed to a uniform mesh, is
// inflated about the model's centre and pulled onto area-weighted surface
// samples by gradient descent on
//   E = w Σ_v |v - NN(v)|² + Σ_edges (|v_a - v_b|² - l²)²
// once per inflation scale, remeshed after each, and finally simplified by
// Garland-Heckbert edge collapse. Being one sheet pulled in from outside,
// it never reaches interior parts, and it spans holes (open windows,
// wheel arches without wheels) and gaps narrower than its triangles.
// Beyond the reference, every stage keeps the wrap from crossing itself
// (see semiconvex_hull) and the result is the same in every run.
#pragma once

#include "ibrflow/data/scene.h"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ibrflow::mesh_semiconvex {

// The defaults are the reference implementation's; lengths are fractions
// of the model size (its bounding-box diagonal), as the reference's γ
// assumes unit-sized models.
struct SemiconvexOptions {
  int samples = 50000;                         // area-weighted surface samples (the NN targets)
  int remesh_vertices = 5000;                  // vertices of the uniform hull between rounds
  std::array<double, 2> inflation{1.2, 1.05};  // scale about the centre before each round
  int iterations = 20;                         // gradient steps per round
  double step = 0.03;                          // γ, on the model scaled to unit size
  double weight = 5;                           // w, of the data term
  double edge_factor = 0.8;                    // l = edge_factor * mean edge length of the uniform hull
  double stop_distance = 0.5;                  // a vertex this close (in l) to its nearest sample stops
  int final_faces = 1000;                      // after the Garland-Heckbert simplification
  std::uint32_t seed = 1;                      // of the surface samples
};

struct SemiconvexStats {
  int vertices = 0, faces = 0;
  bool closed = false;    // no border edge
  bool manifold = false;  // every edge in exactly two faces, every vertex one fan
  int euler = 0;          // V - E + F: 2 for a sphere
  bool self_intersects = true;
  double mean_distance = 0, max_distance = 0;  // hull vertices to the input surface, input units (metres)
  double model_size = 0;                       // the input's bounding-box diagonal
  double edge_length = 0;                      // l, input units
  int rounds = 0;                              // gradient rounds kept
  int vertices_held = 0;   // vertices stopped for a round because their step made the wrap cross itself
  int steps_rejected = 0;  // gradient steps undone (and their round ended) for the same reason
  double seconds = 0;
  std::vector<std::string> notes;  // fallbacks taken (a round or remesh undone, faces kept)
};

struct SemiconvexResult {
  data::TriMesh mesh;
  SemiconvexStats stats;
};

// Called with a fraction in [0, 1] per gradient step and stage; may throw
// to cancel (the exception passes through semiconvex_hull).
using Progress = std::function<void(double fraction, const std::string& message)>;

// Never returns an open or self-intersecting mesh: where a gradient step
// makes the wrap cross itself, the vertices of the crossing faces stay
// where they were for the rest of the round (else the step is undone and
// the round ends); a round that keeps no step is undone; a remesh or the
// simplification that crosses leaves out the faces near the crossings,
// else is dropped. Throws std::invalid_argument saying what is wrong for an
// input without vertices or faces, with bad indices, NaN/inf coordinates,
// zero area, or whose vertices all lie in one plane, and for options out
// of range; open and non-manifold input is what it is for.
SemiconvexResult semiconvex_hull(const data::TriMesh& mesh, const SemiconvexOptions& o = {},
                                 const Progress& progress = {});

// The stats as a manifest's meta holds them.
json stats_json(const SemiconvexStats& s);

}  // namespace ibrflow::mesh_semiconvex
