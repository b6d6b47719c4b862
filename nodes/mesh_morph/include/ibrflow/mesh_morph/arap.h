// As-rigid-as-possible surface deformation (Sorkine & Alexa 2007): the
// positions p' that keep every vertex's one-ring as close to a rotation of
// its rest shape as the constraints allow,
//   E(p') = sum_i sum_{j in N(i)} w_ij |(p'_i - p'_j) - R_i (p_i - p_j)|^2
//         + stiffness * sum_{c} |p'_c - target_c|^2,
// cotangent weights w_ij (negative ones clamped), alternating the local step
// (each R_i from the SVD of its covariance) and the global step (one sparse
// Cholesky factorisation, reused by every iteration). The constraints are
// soft so that silhouette targets found in noisy images cannot tear the
// mesh; a vertex that is far from every constraint is held by a tiny pull
// to its rest position so the system stays definite.
#pragma once

#include "ibrflow/data/scene.h"

#include <Eigen/Core>

#include <vector>

namespace ibrflow::mesh_morph {

struct ArapConstraint {
  int vertex = 0;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double weight = 1;  // relative to the others
};

struct ArapOptions {
  int iterations = 10;
  double stiffness = 100;     // of a unit-weight constraint against the mean cotangent weight
  double rest_weight = 1e-6;  // of every vertex's pull to its rest position, same unit
  double tolerance = 1e-6;    // relative energy change that ends the iterations
};

struct ArapResult {
  std::vector<Eigen::Vector3d> vertices;
  int iterations = 0;
  double energy_start = 0, energy_end = 0;  // ARAP + constraint energy
  double max_constraint_error = 0;          // |p'_c - target_c| after the last iteration
};

// Throws std::invalid_argument for an empty mesh, a face naming a missing
// vertex, a constraint on a missing vertex, or a non-finite coordinate.
// Initial guess: the rest positions.
ArapResult arap_deform(const data::TriMesh& mesh, const std::vector<ArapConstraint>& constraints,
                       const ArapOptions& o = {});

// The ARAP energy of `deformed` against `mesh` with the best rotations.
double arap_energy(const data::TriMesh& mesh, const std::vector<Eigen::Vector3d>& deformed);

}  // namespace ibrflow::mesh_morph
