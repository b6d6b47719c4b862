// The semi-convex hull on soups with holes, non-manifold parts and interior
// parts: what comes out is one closed 2-manifold that stays on the outer
// surface; degenerate input is refused by name; extreme options still work.
#include "ibrflow/cad_database/build.h"
#include "ibrflow/mesh_semiconvex/hull.h"
#include "ibrflow_test/error_of.h"
#include "shapes.h"

#include <gtest/gtest.h>

#include <iostream>
#include <memory>

using namespace ibrflow;
using namespace ibrflow::mesh_semiconvex;
using namespace ibrflow::mesh_semiconvex::shapes;
namespace fs = std::filesystem;

namespace {

// Small enough for a test, dense enough to show the shape.
SemiconvexOptions small() {
  SemiconvexOptions o;
  o.samples = 20000;
  o.remesh_vertices = 3000;
  o.final_faces = 600;
  return o;
}

void expect_sphere(const SemiconvexResult& r) {
  const Checked c = check_mesh(r.mesh);
  EXPECT_EQ(c.boundary_edges, 0);
  EXPECT_EQ(c.non_manifold_edges, 0);
  EXPECT_EQ(c.components, 1);
  EXPECT_EQ(c.euler, 2);
  EXPECT_GT(c.volume, 0) << "faces point inwards";
  EXPECT_TRUE(r.stats.closed);
  EXPECT_TRUE(r.stats.manifold);
  EXPECT_EQ(r.stats.euler, 2);
  EXPECT_FALSE(r.stats.self_intersects);
  EXPECT_EQ(r.stats.vertices, static_cast<int>(r.mesh.vertices.size()));
  EXPECT_EQ(r.stats.faces, static_cast<int>(r.mesh.faces.size()));
}

void print(const std::string& what, const SemiconvexResult& r) {
  std::cout << what << ": " << r.stats.faces << " faces, mean/max distance " << r.stats.mean_distance << "/"
            << r.stats.max_distance << ", l " << r.stats.edge_length << ", rounds " << r.stats.rounds
            << ", steps rejected " << r.stats.steps_rejected << ", " << r.stats.seconds << " s\n";
  for (const auto& n : r.stats.notes) std::cout << "  note: " << n << "\n";
}

}  // namespace

TEST(Hull, OpenNonManifoldCubeGivesAClosedManifoldOnTheCube) {
  const Box cube{{-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}};
  data::TriMesh m;
  add_box(m, cube, true);                                                                   // no top: a hole
  add_quad(m, {-0.5, -0.5, -0.5}, {0.5, -0.5, -0.5}, {0.5, -0.5, 0.5}, {-0.5, -0.5, 0.5});  // a face twice
  add_quad(m, {-0.5, -0.5, -0.5}, {0.5, 0.5, -0.5}, {0.5, 0.5, 0.5},
           {-0.5, -0.5, 0.5});    // a diagonal wall: 3 faces per edge
  m.faces.emplace_back(0, 0, 1);  // and a degenerate face
  const SemiconvexResult r = semiconvex_hull(m, small());
  print("open cube", r);
  expect_sphere(r);
  // Near the closed cube everywhere: across the hole too, which it spans
  // (there, and only there, it is far from the input's faces).
  double worst = 0;
  for (const auto& v : r.mesh.vertices) worst = std::max(worst, std::abs(cube.sdf(v)));
  EXPECT_LT(worst, 0.05) << "a vertex strays from the cube";
  EXPECT_LT(r.stats.mean_distance, 0.05);
  EXPECT_LT(r.stats.max_distance, 0.5);
  EXPECT_NEAR(check_mesh(r.mesh).volume, 1.0, 0.15);
}

TEST(Hull, CarShapeWrapsTheOuterSurfaceOnlyAndIsSmallerThanTheConvexHull) {
  const CarShape car;
  const SemiconvexOptions o = small();
  const SemiconvexResult r = semiconvex_hull(car.mesh(), o);
  print("car shape", r);
  expect_sphere(r);
  // One shell on the outside: no vertex near the seat, every vertex near
  // body or cabin (outside both, the distance to their union is exact).
  double worst = 0, nearest_seat = 1e9;
  for (const auto& v : r.mesh.vertices) {
    worst = std::max(worst, std::abs(std::min(car.body.sdf(v), car.cabin.sdf(v))));
    nearest_seat = std::min(nearest_seat, std::abs(car.seat.sdf(v)));
  }
  // Loosest where it spans the concave edges of cabin and body.
  EXPECT_LT(worst, 0.25);
  EXPECT_LT(r.stats.mean_distance, 0.05);
  EXPECT_GT(nearest_seat, 0.1);
  const double v = check_mesh(r.mesh).volume;
  std::cout << "volume " << v << " (union " << car.union_volume() << ", convex " << car.convex_volume() << ")\n";
  EXPECT_LT(v, car.union_volume() + 0.5 * (car.convex_volume() - car.union_volume()));
  EXPECT_GT(v, 0.95 * car.union_volume());
  EXPECT_NEAR(r.stats.faces, o.final_faces, 0.05 * o.final_faces);
}

TEST(Hull, StatsMeasureTheDistanceToTheInputInItsUnits) {
  // The same car a thousand times larger and moved: the same wrap, scaled.
  const CarShape car;
  data::TriMesh big = car.mesh();
  for (auto& v : big.vertices) v = 1000 * v + Vector3d(5e4, -3e4, 100);
  const SemiconvexResult a = semiconvex_hull(car.mesh(), small());
  const SemiconvexResult b = semiconvex_hull(big, small());
  expect_sphere(b);
  EXPECT_NEAR(b.stats.model_size, 1000 * a.stats.model_size, 1e-6 * b.stats.model_size);
  EXPECT_NEAR(b.stats.mean_distance, 1000 * a.stats.mean_distance, 50 * a.stats.mean_distance);
  EXPECT_NEAR(b.stats.edge_length, 1000 * a.stats.edge_length, 10 * a.stats.edge_length);
  EXPECT_NEAR(check_mesh(b.mesh).volume, 1e9 * check_mesh(a.mesh).volume, 0.02 * 1e9 * check_mesh(a.mesh).volume);
}

// Run after run, whatever the heap's state: where a model has coplanar
// vertices (the boxes; a TORCS car's flat floor) an unordered convex hull
// would triangulate them by address.
TEST(Hull, TheSameInputGivesTheSameWrap) {
  std::vector<data::TriMesh> models{CarShape().mesh()};
  const fs::path torcs = fs::path(IBRFLOW_SHARED_DIR) / "data/cad-cars/car5-trb1/model.obj";
  if (fs::exists(torcs)) models.push_back(cad_database::normalise_model(torcs, {}).mesh.to_trimesh());
  for (const auto& model : models) {
    const SemiconvexResult a = semiconvex_hull(model, small());
    // Holes of node sizes, freed out of order, so that new nodes come in
    // another address order.
    std::vector<std::unique_ptr<char[]>> clutter;
    for (int i = 0; i < 20000; ++i) clutter.emplace_back(new char[static_cast<std::size_t>(16 + (i * 37) % 160)]);
    for (std::size_t i = 0; i < clutter.size(); i += 1 + (i * 7919) % 3) clutter[i].reset();
    const SemiconvexResult b = semiconvex_hull(model, small());
    ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
    ASSERT_EQ(a.mesh.faces.size(), b.mesh.faces.size());
    for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]) << i;
    for (std::size_t i = 0; i < a.mesh.faces.size(); ++i) ASSERT_EQ(a.mesh.faces[i], b.mesh.faces[i]) << i;
  }
}

TEST(Hull, DegenerateInputIsRefusedSayingWhatIsWrong) {
  const auto error = [](const data::TriMesh& m) {
    return ibrflow::test::error_of<std::invalid_argument>([&] { semiconvex_hull(m, small()); });
  };
  EXPECT_NE(error({}).find("no vertices"), std::string::npos);
  data::TriMesh no_faces;
  no_faces.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  EXPECT_NE(error(no_faces).find("no faces"), std::string::npos);

  data::TriMesh flat;
  add_quad(flat, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
  add_quad(flat, {2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0});
  EXPECT_NE(error(flat).find("one plane"), std::string::npos) << error(flat);

  data::TriMesh nan = CarShape().mesh();
  nan.vertices[5].y() = std::nan("");
  EXPECT_NE(error(nan).find("vertex 5 is not finite"), std::string::npos) << error(nan);
  data::TriMesh inf = CarShape().mesh();
  inf.vertices[2].x() = INFINITY;
  EXPECT_NE(error(inf).find("vertex 2 is not finite"), std::string::npos) << error(inf);

  data::TriMesh index = CarShape().mesh();
  index.faces[3][1] = 100000;
  EXPECT_NE(error(index).find("face 3 names vertex 100000"), std::string::npos) << error(index);

  data::TriMesh zero;  // four vertices in 3D, every face degenerate
  zero.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  zero.faces = {{0, 0, 1}, {2, 2, 3}, {1, 3, 3}};
  EXPECT_NE(error(zero).find("zero area"), std::string::npos) << error(zero);

  data::TriMesh line;
  line.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  line.faces = {{0, 1, 2}, {1, 2, 3}};
  EXPECT_NE(error(line).find("zero area"), std::string::npos) << error(line);
}

TEST(Hull, ExtremeOptionsStillGiveAClosedManifold) {
  const data::TriMesh car = CarShape().mesh();
  SemiconvexOptions few = small();
  few.final_faces = 20;
  few.samples = 100;
  const SemiconvexResult a = semiconvex_hull(car, few);
  print("20 faces, 100 samples", a);
  expect_sphere(a);
  EXPECT_LE(a.stats.faces, 40);

  SemiconvexOptions coarse;
  coarse.remesh_vertices = 20;
  coarse.samples = 10;
  coarse.final_faces = 4;
  coarse.iterations = 3;
  const SemiconvexResult b = semiconvex_hull(car, coarse);
  print("20 remesh vertices, 4 faces", b);
  expect_sphere(b);

  SemiconvexOptions none = small();
  none.iterations = 0;
  none.inflation = {1.0, 1.0};
  none.step = 0;
  const SemiconvexResult n = semiconvex_hull(car, none);
  expect_sphere(n);
  EXPECT_EQ(n.stats.rounds, 0);

  SemiconvexOptions wild = small();
  wild.step = 1.0;
  wild.weight = 1000;
  wild.stop_distance = 0;
  wild.inflation = {3.0, 3.0};
  const SemiconvexResult w = semiconvex_hull(car, wild);
  print("wild steps", w);
  expect_sphere(w);
  EXPECT_EQ(w.stats.rounds, 0);  // undone: the convex hull, not one inflated 9 times
  EXPECT_LT(w.stats.mean_distance, 0.1 * w.stats.model_size);

  SemiconvexOptions bad = small();
  bad.final_faces = 2;
  EXPECT_NE(ibrflow::test::error_of<std::invalid_argument>([&] { semiconvex_hull(car, bad); }).find("final_faces"),
            std::string::npos);
}

TEST(Hull, ProgressRisesAndAThrowCancels) {
  const data::TriMesh car = CarShape().mesh();
  SemiconvexOptions o = small();
  o.iterations = 4;
  std::vector<double> seen;
  semiconvex_hull(car, o, [&](double f, const std::string&) { seen.push_back(f); });
  ASSERT_GE(seen.size(), 4u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_NEAR(seen.back(), 1.0, 1e-9);
  struct Stop {};
  int calls = 0;
  EXPECT_THROW(semiconvex_hull(car, o,
                               [&](double, const std::string&) {
                                 if (++calls == 3) throw Stop{};
                               }),
               Stop);
  EXPECT_EQ(calls, 3);
}
