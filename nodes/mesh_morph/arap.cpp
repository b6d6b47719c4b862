#include "ibrflow/mesh_morph/arap.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace ibrflow::mesh_morph {
namespace {

using Vec3 = Eigen::Vector3d;

struct Edge {
  int i, j;
  double w;
};

// Symmetric cotangent weights per undirected edge: half the sum of the
// cotangents of the angles opposite it (Pinkall & Polthier 1993). Negative
// sums (obtuse triangles) are clamped to a small positive value: a zero
// would cut the edge from the Laplacian.
std::vector<Edge> cotangent_edges(const data::TriMesh& m, double& mean_w) {
  std::map<std::pair<int, int>, double> w;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
      const Vec3 u = m.vertices[static_cast<std::size_t>(a)] - m.vertices[static_cast<std::size_t>(c)];
      const Vec3 v = m.vertices[static_cast<std::size_t>(b)] - m.vertices[static_cast<std::size_t>(c)];
      const double s = u.cross(v).norm();
      const double cot = s > 1e-300 ? u.dot(v) / s : 0.0;
      w[{std::min(a, b), std::max(a, b)}] += 0.5 * cot;
    }
  std::vector<Edge> out;
  double sum = 0;
  for (const auto& [k, v] : w) sum += std::max(v, 0.0);
  mean_w = w.empty() ? 1.0 : std::max(sum / static_cast<double>(w.size()), 1e-12);
  for (const auto& [k, v] : w) out.push_back({k.first, k.second, std::max(v, 1e-3 * mean_w)});
  return out;
}

void check(const data::TriMesh& m, const std::vector<ArapConstraint>& cs) {
  if (m.vertices.empty() || m.faces.empty()) throw std::invalid_argument("ARAP: the mesh is empty");
  const int n = static_cast<int>(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (!m.vertices[i].allFinite()) throw std::invalid_argument("ARAP: vertex " + std::to_string(i) + " is not finite");
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.faces[f][k] < 0 || m.faces[f][k] >= n)
        throw std::invalid_argument("ARAP: face " + std::to_string(f) + " names vertex " +
                                    std::to_string(m.faces[f][k]) + " of " + std::to_string(n));
  for (const auto& c : cs) {
    if (c.vertex < 0 || c.vertex >= n)
      throw std::invalid_argument("ARAP: a constraint names vertex " + std::to_string(c.vertex) + " of " +
                                  std::to_string(n));
    if (!c.target.allFinite() || !std::isfinite(c.weight) || c.weight < 0)
      throw std::invalid_argument("ARAP: the constraint on vertex " + std::to_string(c.vertex) + " is not finite");
  }
}

// Best rotation per vertex (local step).
std::vector<Eigen::Matrix3d> rotations(const data::TriMesh& m, const std::vector<Edge>& edges,
                                       const std::vector<Vec3>& p) {
  std::vector<Eigen::Matrix3d> S(m.vertices.size(), Eigen::Matrix3d::Zero());
  for (const auto& e : edges) {
    const Vec3 r = m.vertices[static_cast<std::size_t>(e.i)] - m.vertices[static_cast<std::size_t>(e.j)];
    const Vec3 d = p[static_cast<std::size_t>(e.i)] - p[static_cast<std::size_t>(e.j)];
    const Eigen::Matrix3d c = e.w * r * d.transpose();
    S[static_cast<std::size_t>(e.i)] += c;
    S[static_cast<std::size_t>(e.j)] += c;  // (-r)(-d)^T
  }
  std::vector<Eigen::Matrix3d> R(S.size());
  for (std::size_t i = 0; i < S.size(); ++i) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(S[i], Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d U = svd.matrixU();
    R[i] = svd.matrixV() * U.transpose();
    if (R[i].determinant() < 0) {  // a reflection: flip the axis of the smallest singular value
      U.col(2) *= -1;
      R[i] = svd.matrixV() * U.transpose();
    }
  }
  return R;
}

double energy(const data::TriMesh& m, const std::vector<Edge>& edges, const std::vector<Vec3>& p,
              const std::vector<Eigen::Matrix3d>& R) {
  double e = 0;
  for (const auto& ed : edges) {
    const Vec3 r = m.vertices[static_cast<std::size_t>(ed.i)] - m.vertices[static_cast<std::size_t>(ed.j)];
    const Vec3 d = p[static_cast<std::size_t>(ed.i)] - p[static_cast<std::size_t>(ed.j)];
    e += ed.w * ((d - R[static_cast<std::size_t>(ed.i)] * r).squaredNorm() +
                 (d - R[static_cast<std::size_t>(ed.j)] * r).squaredNorm());
  }
  return e;
}

}  // namespace

double arap_energy(const data::TriMesh& mesh, const std::vector<Vec3>& deformed) {
  check(mesh, {});
  if (deformed.size() != mesh.vertices.size()) throw std::invalid_argument("ARAP: vertex counts differ");
  double mean_w = 1;
  const auto edges = cotangent_edges(mesh, mean_w);
  return energy(mesh, edges, deformed, rotations(mesh, edges, deformed));
}

ArapResult arap_deform(const data::TriMesh& mesh, const std::vector<ArapConstraint>& constraints,
                       const ArapOptions& o) {
  check(mesh, constraints);
  const int n = static_cast<int>(mesh.vertices.size());
  double mean_w = 1;
  const std::vector<Edge> edges = cotangent_edges(mesh, mean_w);
  // Global step: (L + K) p' = b(R) + K t, L the cotangent Laplacian, K the
  // constraints' and the rest pull's diagonal.
  std::vector<double> diag(static_cast<std::size_t>(n), o.rest_weight * mean_w);
  std::vector<Vec3> pull(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    pull[static_cast<std::size_t>(i)] = o.rest_weight * mean_w * mesh.vertices[static_cast<std::size_t>(i)];
  for (const auto& c : constraints) {
    const double k = o.stiffness * mean_w * c.weight;
    diag[static_cast<std::size_t>(c.vertex)] += k;
    pull[static_cast<std::size_t>(c.vertex)] += k * c.target;
  }
  std::vector<Eigen::Triplet<double>> tr;
  for (const auto& e : edges) {
    // Each undirected edge appears in both one-rings: 2 w on the diagonal terms.
    tr.emplace_back(e.i, e.i, 2 * e.w);
    tr.emplace_back(e.j, e.j, 2 * e.w);
    tr.emplace_back(e.i, e.j, -2 * e.w);
    tr.emplace_back(e.j, e.i, -2 * e.w);
  }
  for (int i = 0; i < n; ++i) tr.emplace_back(i, i, diag[static_cast<std::size_t>(i)]);
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(tr.begin(), tr.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) throw std::invalid_argument("ARAP: the system could not be factorised");

  ArapResult res;
  res.vertices = mesh.vertices;
  const auto total = [&](const std::vector<Vec3>& p, const std::vector<Eigen::Matrix3d>& R) {
    double e = energy(mesh, edges, p, R);
    for (const auto& c : constraints)
      e += o.stiffness * mean_w * c.weight * (p[static_cast<std::size_t>(c.vertex)] - c.target).squaredNorm();
    return e;
  };
  std::vector<Eigen::Matrix3d> R(static_cast<std::size_t>(n), Eigen::Matrix3d::Identity());
  res.energy_start = total(res.vertices, R);
  double last = res.energy_start;
  for (int it = 0; it < o.iterations; ++it) {
    Eigen::MatrixXd b(n, 3);
    for (int i = 0; i < n; ++i) b.row(i) = pull[static_cast<std::size_t>(i)].transpose();
    for (const auto& e : edges) {
      const Vec3 r = mesh.vertices[static_cast<std::size_t>(e.i)] - mesh.vertices[static_cast<std::size_t>(e.j)];
      const Vec3 rhs = e.w * (R[static_cast<std::size_t>(e.i)] + R[static_cast<std::size_t>(e.j)]) * r;
      b.row(e.i) += rhs.transpose();
      b.row(e.j) -= rhs.transpose();
    }
    const Eigen::MatrixXd x = solver.solve(b);
    if (solver.info() != Eigen::Success || !x.allFinite()) throw std::invalid_argument("ARAP: the solve failed");
    for (int i = 0; i < n; ++i) res.vertices[static_cast<std::size_t>(i)] = x.row(i).transpose();
    R = rotations(mesh, edges, res.vertices);
    const double e = total(res.vertices, R);
    res.iterations = it + 1;
    const bool done = std::abs(last - e) <= o.tolerance * std::max(last, 1e-300);
    last = e;
    if (done) break;
  }
  res.energy_end = last;
  for (const auto& c : constraints)
    res.max_constraint_error =
        std::max(res.max_constraint_error, (res.vertices[static_cast<std::size_t>(c.vertex)] - c.target).norm());
  return res;
}

}  // namespace ibrflow::mesh_morph
