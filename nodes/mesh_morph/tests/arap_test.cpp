// ARAP on meshes with known answers: constraints that are a rigid motion
// give that motion exactly (zero energy); pulling one pole of a sphere with
// the other held moves the pulled side smoothly, keeps the far side, and
// costs less ARAP energy than moving the pulled vertices alone; bad input
// is refused by name.
#include "ibrflow/mesh_morph/arap.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <map>

using namespace ibrflow;
using namespace ibrflow::mesh_morph;

namespace {

data::TriMesh icosphere(int levels) {
  data::TriMesh m;
  const double t = (1 + std::sqrt(5.0)) / 2;
  for (const auto& v : std::vector<Eigen::Vector3d>{{-1, t, 0},
                                                    {1, t, 0},
                                                    {-1, -t, 0},
                                                    {1, -t, 0},
                                                    {0, -1, t},
                                                    {0, 1, t},
                                                    {0, -1, -t},
                                                    {0, 1, -t},
                                                    {t, 0, -1},
                                                    {t, 0, 1},
                                                    {-t, 0, -1},
                                                    {-t, 0, 1}})
    m.vertices.push_back(v.normalized());
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    const auto midpoint = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back(
          (m.vertices[static_cast<std::size_t>(a)] + m.vertices[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(m.vertices.size()) - 1;
    };
    std::vector<Eigen::Vector3i> faces;
    for (const auto& f : m.faces) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      faces.push_back({f[0], a, c});
      faces.push_back({f[1], b, a});
      faces.push_back({f[2], c, b});
      faces.push_back({a, b, c});
    }
    m.faces = faces;
  }
  return m;
}

}  // namespace

TEST(Arap, ARigidMotionOfTheConstraintsMovesTheMeshRigidly) {
  const data::TriMesh m = icosphere(2);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.3, -0.2, 1.5);
  std::vector<ArapConstraint> cs;
  for (int i = 0; i < static_cast<int>(m.vertices.size()); i += 7)
    cs.push_back({i, R * m.vertices[static_cast<std::size_t>(i)] + t, 1.0});
  ArapOptions o;
  o.iterations = 30;
  const ArapResult r = arap_deform(m, cs, o);
  double worst = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    worst = std::max(worst, (r.vertices[i] - (R * m.vertices[i] + t)).norm());
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(arap_energy(m, r.vertices), 1e-6);
  EXPECT_LT(r.energy_end, r.energy_start);
}

TEST(Arap, PullingAPoleDeformsSmoothlyAndKeepsTheOtherPole) {
  const data::TriMesh m = icosphere(3);
  std::vector<ArapConstraint> cs;
  std::vector<Eigen::Vector3d> naive = m.vertices;
  for (int i = 0; i < static_cast<int>(m.vertices.size()); ++i) {
    const Eigen::Vector3d& v = m.vertices[static_cast<std::size_t>(i)];
    if (v.z() > 0.9) {
      cs.push_back({i, v + Eigen::Vector3d(0, 0, 0.4), 1.0});
      naive[static_cast<std::size_t>(i)] += Eigen::Vector3d(0, 0, 0.4);
    } else if (v.z() < -0.9) {
      cs.push_back({i, v, 1.0});
    }
  }
  ASSERT_GT(cs.size(), 10u);
  ArapOptions o;
  o.iterations = 20;
  const ArapResult r = arap_deform(m, cs, o);
  EXPECT_LT(r.max_constraint_error, 0.02);
  // The equator is pulled up part of the way; the far pole stays.
  double equator = 0;
  int ne = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (std::abs(m.vertices[i].z()) < 0.05) equator += r.vertices[i].z() - m.vertices[i].z(), ++ne;
  ASSERT_GT(ne, 0);
  equator /= ne;
  EXPECT_GT(equator, 0.05);
  EXPECT_LT(equator, 0.35);
  EXPECT_LT(arap_energy(m, r.vertices), arap_energy(m, naive));
  // No face turned over.
  for (const auto& f : m.faces) {
    const auto n0 = (m.vertices[static_cast<std::size_t>(f[1])] - m.vertices[static_cast<std::size_t>(f[0])])
                        .cross(m.vertices[static_cast<std::size_t>(f[2])] - m.vertices[static_cast<std::size_t>(f[0])]);
    const auto n1 = (r.vertices[static_cast<std::size_t>(f[1])] - r.vertices[static_cast<std::size_t>(f[0])])
                        .cross(r.vertices[static_cast<std::size_t>(f[2])] - r.vertices[static_cast<std::size_t>(f[0])]);
    EXPECT_GT(n0.dot(n1), 0);
  }
}

TEST(Arap, NoConstraintKeepsTheRestShape) {
  const data::TriMesh m = icosphere(1);
  const ArapResult r = arap_deform(m, {});
  for (std::size_t i = 0; i < m.vertices.size(); ++i) EXPECT_LT((r.vertices[i] - m.vertices[i]).norm(), 1e-9);
}

TEST(Arap, BadInputIsRefusedByName) {
  data::TriMesh m = icosphere(0);
  const auto message = [](const data::TriMesh& mm, const std::vector<ArapConstraint>& cs) {
    try {
      arap_deform(mm, cs);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message({}, {}).find("empty"), std::string::npos);
  EXPECT_NE(message(m, {{99, {0, 0, 0}, 1}}).find("vertex 99"), std::string::npos);
  EXPECT_NE(message(m, {{0, {NAN, 0, 0}, 1}}).find("not finite"), std::string::npos);
  data::TriMesh bad = m;
  bad.faces.push_back({0, 1, 50});
  EXPECT_NE(message(bad, {}).find("face 20"), std::string::npos);
  bad = m;
  bad.vertices[3].x() = INFINITY;
  EXPECT_NE(message(bad, {}).find("vertex 3"), std::string::npos);
}
