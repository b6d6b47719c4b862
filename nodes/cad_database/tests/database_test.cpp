// ibr.cad.database on procedural cars written by the test: normalisation,
// the 108 viewpoints, renders, descriptors; bad models; the shared TORCS
// cars when they are there.
#include "ibrflow/cad_database/build.h"
#include "ibrflow/cad_database/database.h"
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <fstream>
#include <iostream>

using namespace ibrflow;
using namespace ibrflow::cad_database;
namespace fs = std::filesystem;

namespace {

Graph one_node(const fs::path& dir, json params) {
  Graph g;
  g.id = "db";
  g.base_dir = dir;
  g.nodes.push_back(ibrflow::test::node("db", "ibr.cad.database", std::move(params)));
  return g;
}

// Two procedural cars in dir/cars.
fs::path write_cars(const fs::path& dir, int n = 2) {
  const auto shapes = procedural_car_shapes();
  for (int i = 0; i < n; ++i) write_procedural_car(dir / "cars", shapes[static_cast<std::size_t>(i)]);
  return dir / "cars";
}

scene_synthetic::SceneModel cube(bool open, bool fin) {
  scene_synthetic::SceneModel m;
  scene_synthetic::MeshPart p;
  const auto v = [&](float x, float y, float z) {
    scene_synthetic::Vertex q;
    q.position = {x, y, z};
    p.vertices.push_back(q);
    p.indices.push_back(static_cast<std::uint32_t>(p.indices.size()));
  };
  const auto quad = [&](std::array<std::array<float, 3>, 4> c) {
    v(c[0][0], c[0][1], c[0][2]), v(c[1][0], c[1][1], c[1][2]), v(c[2][0], c[2][1], c[2][2]);
    v(c[0][0], c[0][1], c[0][2]), v(c[2][0], c[2][1], c[2][2]), v(c[3][0], c[3][1], c[3][2]);
  };
  quad({{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}});
  if (!open) quad({{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}});
  quad({{{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}});
  quad({{{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}}});
  quad({{{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}});
  quad({{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}});
  if (fin) quad({{{0, 0, 0}, {1, 0, 0}, {1, -1, -1}, {0, -1, -1}}});  // a third face on the edge y = z = 0
  m.parts.push_back(p);
  return m;
}

}  // namespace

TEST(Database, DefaultsAreTheParamsStruct) {
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  ibrflow::test::expect_struct_defaults(rt.registry(), "ibr.cad.database", param_table());
}

TEST(Database, TheThesisGridHas108ViewpointsElevationMajor) {
  const auto v = viewpoints(view_grid(BuildOptions{}));
  ASSERT_EQ(v.size(), 108u);
  EXPECT_EQ(v[0].azimuth_deg, 0);
  EXPECT_EQ(v[35].azimuth_deg, 350);
  EXPECT_EQ(v[36].elevation_deg, 10);
  EXPECT_EQ(v[107].elevation_deg, 20);
  EXPECT_THROW(viewpoints({0.0, {0}}), std::invalid_argument);
  EXPECT_THROW(viewpoints({10.0, {}}), std::invalid_argument);
}

TEST(Database, RenderCameraLooksAtTheModelAndFitsIt) {
  const Eigen::Vector3d dims(4.5, 1.8, 1.4);
  for (const Viewpoint& vp : viewpoints(view_grid(BuildOptions{}))) {
    const data::Camera c = render_camera(dims, vp, 128, 8.0);
    Eigen::Vector2d px;
    ASSERT_TRUE(c.project({0, 0, 0.7}, px));
    EXPECT_NEAR(px.x(), 64, 1e-6);
    EXPECT_NEAR(px.y(), 64, 1e-6);
    for (double x : {-2.25, 2.25})
      for (double y : {-0.9, 0.9})
        for (double z : {0.0, 1.4}) {
          ASSERT_TRUE(c.project({x, y, z}, px));
          EXPECT_TRUE(px.x() > 0 && px.x() < 128 && px.y() > 0 && px.y() < 128) << vp.azimuth_deg;
        }
  }
  // Closer than the model's bounding sphere: the camera backs off instead of sitting inside it.
  const data::Camera near = render_camera(dims, {0, 0, 0}, 64, 0.1);
  EXPECT_GT((near.centre() - Eigen::Vector3d(0, 0, 0.7)).norm(), 0.5 * dims.norm());
}

TEST(Database, EdgeCountsFindOpenBordersAndNonManifoldEdges) {
  EXPECT_EQ(edge_counts(cube(false, false)).boundary, 0);
  EXPECT_EQ(edge_counts(cube(false, false)).non_manifold, 0);
  EXPECT_EQ(edge_counts(cube(true, false)).boundary, 4);
  EXPECT_EQ(edge_counts(cube(false, true)).non_manifold, 1);
}

TEST(Database, BuildsNormalisedRendersAndDescriptorsOfEveryModel) {
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  const fs::path cars = write_cars(rt.dir());
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = rt.run(one_node(rt.dir(), {{"models", cars.string()}, {"size", 96}}));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  std::cout << "2 models x 108 renders: "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
  const Database db = read_database(rt.output(r, "db", "database"));
  ASSERT_EQ(db.models.size(), 2u);
  ASSERT_EQ(db.views.size(), 108u);
  EXPECT_EQ(db.descriptors.rows, 216);
  EXPECT_EQ(db.descriptors.cols, descriptor_dims());
  // Models come sorted by folder: hatchback, then sedan.
  const auto shapes = procedural_car_shapes();
  for (int m = 0; m < 2; ++m) {
    const CadModel& c = db.models[static_cast<std::size_t>(m)];
    const CarShape& s = shapes[m == 0 ? 1 : 0];
    EXPECT_EQ(c.name, s.name);
    EXPECT_NEAR(c.dimensions.x(), s.length, 1e-4);
    EXPECT_NEAR(c.dimensions.y(), s.width, 1e-4);
    EXPECT_NEAR(c.dimensions.z(), s.height, 1e-4);
    for (int v : {0, 9, 27, 45}) {
      const cv::Mat mask = db.mask(m, v);
      ASSERT_EQ(mask.rows, 96);
      EXPECT_GT(cv::countNonZero(mask), 500) << c.name << " view " << v;
      // The model's centre projects to the image centre.
      const cv::Rect b = db.mask_box(m, v);
      EXPECT_NEAR(b.x + 0.5 * b.width, 48, 6) << c.name << " view " << v;
    }
    // Seen from the side (azimuth 90) a car is wider than from the front (0).
    EXPECT_GT(db.mask_box(m, 9).width, 1.8 * db.mask_box(m, 0).width) << c.name;
    const cv::Mat d = db.depth(m, 9);
    double lo, hi;
    cv::minMaxLoc(d, &lo, &hi, nullptr, nullptr, db.mask(m, 9));
    EXPECT_GT(lo, 8.0 - 1.0);
    EXPECT_LT(hi, 8.0 + 1.0);
    // Descriptors are unit vectors; a render matches itself best.
    EXPECT_NEAR(cv::norm(db.descriptors.row(m * 108 + 9)), 1.0, 1e-4);
  }
  // The two shapes are told apart: a sedan's side view is nearer the
  // sedan's neighbouring azimuth than the hatchback's same view.
  const double same = db.descriptors.row(9).dot(db.descriptors.row(10));
  const double other = db.descriptors.row(9).dot(db.descriptors.row(108 + 9));
  EXPECT_GT(same, other);
}

TEST(Database, ExcludeLeavesModelsOutByName) {
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  const fs::path cars = write_cars(rt.dir(), 3);
  const RunResult r = rt.run(one_node(rt.dir(), {{"models", cars.string()},
                                                 {"exclude", "hatchback; van"},
                                                 {"size", 48},
                                                 {"azimuth_step_deg", 90},
                                                 {"elevation_max_deg", 0}}));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Database db = read_database(rt.output(r, "db", "database"));
  ASSERT_EQ(db.models.size(), 1u);
  EXPECT_EQ(db.models[0].name, "sedan");
  EXPECT_EQ(db.views.size(), 4u);
}

TEST(Database, BadModelsAreSkippedByNameOrFailTheNodeWhenStrict) {
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  const fs::path cars = write_cars(rt.dir(), 1);
  fs::create_directories(cars / "broken");
  std::ofstream(cars / "broken" / "model.obj") << "this is not an OBJ file\nf 1 2 3\n";
  fs::create_directories(cars / "flat");
  std::ofstream(cars / "flat" / "model.obj") << "v 0 0 0\nv 1 0 0\nv 0 0 1\nv 1 0 1\nf 1 2 3\nf 2 4 3\n";
  const json p = {{"models", cars.string()}, {"size", 48}, {"azimuth_step_deg", 120}, {"elevation_max_deg", 0}};
  const RunResult r = rt.run(one_node(rt.dir(), p));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Artifact a = rt.output(r, "db", "database");
  const Database db = read_database(a);
  ASSERT_EQ(db.models.size(), 1u);
  const json j = json::parse(std::ifstream(a.file("database.json")));
  ASSERT_EQ(j.at("skipped").size(), 2u);
  const std::string s = j.at("skipped").dump();
  EXPECT_NE(s.find("broken"), std::string::npos) << s;
  EXPECT_NE(s.find("degenerate"), std::string::npos) << s;

  json strict = p;
  strict["strict"] = true;
  const RunResult rs = rt.run(one_node(rt.dir(), strict));
  ASSERT_FALSE(rs.ok());
  EXPECT_NE(rs.nodes[0].error.find("broken"), std::string::npos) << rs.nodes[0].error;
}

TEST(Database, NoUsableModelIsAnErrorNamingTheFolderAndEveryReason) {
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  fs::create_directories(rt.dir() / "empty");
  RunResult r = rt.run(one_node(rt.dir(), {{"models", (rt.dir() / "empty").string()}}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.nodes[0].error.find("no mesh file"), std::string::npos) << r.nodes[0].error;
  fs::create_directories(rt.dir() / "bad");
  std::ofstream(rt.dir() / "bad" / "a.obj") << "garbage\n";
  r = rt.run(one_node(rt.dir(), {{"models", (rt.dir() / "bad").string()}}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.nodes[0].error.find("no usable model"), std::string::npos) << r.nodes[0].error;
  EXPECT_NE(r.nodes[0].error.find("a.obj"), std::string::npos) << r.nodes[0].error;
}

// The TORCS cars of the shared data: every model loads, is car-sized, and
// the database build time per model is reported (target: <= 3 s per model).
TEST(Database, SharedTorcsCarsAreCarSized) {
  const fs::path cars = fs::path(IBRFLOW_SHARED_DIR) / "data/cad-cars";
  if (!fs::exists(cars)) GTEST_SKIP() << "no " << cars;
  ibrflow::test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  const RunResult r = rt.run(one_node(rt.dir(), {{"models", cars.string()}}));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Database db = read_database(rt.output(r, "db", "database"));
  EXPECT_EQ(db.models.size(), 14u);
  for (const auto& m : db.models) {
    EXPECT_GT(m.dimensions.x(), 2.5) << m.name;
    EXPECT_LT(m.dimensions.x(), 6.5) << m.name;
    EXPECT_GT(m.dimensions.x(), m.dimensions.y()) << m.name;
    std::cout << m.name << ": " << m.dimensions.transpose() << " m, " << m.triangles << " triangles, "
              << m.boundary_edges << " open, " << m.non_manifold_edges << " non-manifold edges\n";
  }
  std::cout << "wall " << r.nodes[0].wall_s << " s for " << db.models.size() << " models\n";
}
