// ibr.mesh.semiconvex through the registry and executor: on a mesh port,
// on a model of a tiny database (ibr.cad.database of a procedural car),
// and the errors of linking neither, both, or naming no such model.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow/mesh_semiconvex/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"
#include "shapes.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::mesh_semiconvex;
namespace fs = std::filesystem;

namespace {

// The node's options in tests: small and quick.
json small_params(json extra = json::object()) {
  json p = {{"samples", 6000}, {"remesh_vertices", 600}, {"final_faces", 300}};
  p.update(extra);
  return p;
}

class Node : public ::testing::Test {
 protected:
  void SetUp() override {
    register_mesh_semiconvex_nodes(rt_.registry());
    register_cad_database_nodes(rt_.registry());
    rt_.registry().add(NodeTypeBuilder("test.mesh", 1)
                           .output("mesh", DataType::Mesh, "the car shape")
                           .run([](NodeContext& ctx) {
                             data::write_mesh_ply(ctx.output("mesh").path("mesh.ply"), shapes::CarShape().mesh());
                           })
                           .build());
    rt_.registry().add(NodeTypeBuilder("test.flat", 1)
                           .output("mesh", DataType::Mesh, "a square")
                           .run([](NodeContext& ctx) {
                             data::TriMesh m;
                             shapes::add_quad(m, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0});
                             data::write_mesh_ply(ctx.output("mesh").path("mesh.ply"), m);
                           })
                           .build());
  }
  // A database of one procedural car, 3 small renders.
  GraphNode database() {
    cad_database::write_procedural_car(rt_.dir() / "cars", cad_database::procedural_car_shapes()[0]);
    return ibrflow::test::node(
        "db", "ibr.cad.database",
        {{"models", (rt_.dir() / "cars").string()}, {"size", 48}, {"azimuth_step_deg", 120}, {"elevation_max_deg", 0}});
  }
  Graph graph(std::vector<GraphNode> nodes, std::vector<std::string> links) {
    Graph g;
    g.id = "hull";
    g.base_dir = rt_.dir();
    g.nodes = std::move(nodes);
    for (const auto& l : links) g.links.push_back(ibrflow::test::link(l));
    return g;
  }
  std::string error_of(const RunResult& r) {
    const NodeStats* s = r.find("hull");
    return s ? s->error : "no node 'hull'";
  }
  ibrflow::test::Runtime rt_;
};

}  // namespace

TEST_F(Node, DefaultsAreTheParamsStruct) {
  const NodeType* t = rt_.registry().find("ibr.mesh.semiconvex");
  ASSERT_NE(t, nullptr);
  json defaults = t->default_params();
  EXPECT_EQ(defaults.at("model"), "");
  defaults.erase("model");  // the node's own, not the algorithm's
  EXPECT_EQ(semiconvex_param_table().write(SemiconvexOptions{}), defaults);
  EXPECT_EQ(semiconvex_param_table().write(semiconvex_param_table().read(defaults)), defaults);
}

TEST_F(Node, WrapsTheMeshOfAMeshPort) {
  const RunResult r = rt_.run(graph(
      {ibrflow::test::node("src", "test.mesh"), ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params())},
      {"src.mesh -> hull.mesh"}));
  ASSERT_TRUE(r.ok()) << error_of(r);
  const Artifact a = rt_.output(r, "hull", "mesh");
  const data::TriMesh m = data::read_mesh_ply(a.file("mesh.ply"));
  const shapes::Checked c = shapes::check_mesh(m);
  EXPECT_EQ(c.boundary_edges + c.non_manifold_edges, 0);
  EXPECT_EQ(c.euler, 2);
  const json& s = a.meta().at("semiconvex");
  EXPECT_EQ(s.at("faces").get<int>(), static_cast<int>(m.faces.size()));
  EXPECT_TRUE(s.at("closed").get<bool>());
  EXPECT_TRUE(s.at("manifold").get<bool>());
  EXPECT_FALSE(s.at("self_intersects").get<bool>());
  EXPECT_LT(s.at("max_distance").get<double>(), 0.35);
  EXPECT_EQ(a.meta().at("source").at("input"), "mesh");
  bool progressed = false;
  for (const auto& p : rt_.progress()) progressed = progressed || p.rfind("hull:", 0) == 0;
  EXPECT_TRUE(progressed);
}

TEST_F(Node, WrapsAModelOfADatabaseInItsMetres) {
  const std::string name = cad_database::procedural_car_shapes()[0].name;
  const RunResult r =
      rt_.run(graph({database(), ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params({{"model", name}}))},
                    {"db.database -> hull.database"}));
  ASSERT_TRUE(r.ok()) << error_of(r);
  const Artifact a = rt_.output(r, "hull", "mesh");
  const data::TriMesh m = data::read_mesh_ply(a.file("mesh.ply"));
  EXPECT_EQ(shapes::check_mesh(m).euler, 2);
  EXPECT_EQ(a.meta().at("source").at("model"), name);
  const json& s = a.meta().at("semiconvex");
  std::cout << "procedural " << name << ": " << s.dump() << "\n";
  EXPECT_TRUE(s.at("closed").get<bool>() && s.at("manifold").get<bool>());
  // A car of 4.5 m: the wrap lies within a few centimetres of it.
  EXPECT_NEAR(s.at("model_size").get<double>(), 5, 0.6);
  EXPECT_LT(s.at("mean_distance").get<double>(), 0.08);
}

TEST_F(Node, NamesTheModelsWhenTheModelIsUnknownOrMissing) {
  const RunResult r =
      rt_.run(graph({database(), ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params({{"model", "tank"}}))},
                    {"db.database -> hull.database"}));
  ASSERT_FALSE(r.ok());
  const std::string e = error_of(r);
  EXPECT_NE(e.find("no model 'tank'"), std::string::npos) << e;
  EXPECT_NE(e.find(cad_database::procedural_car_shapes()[0].name), std::string::npos) << e;
  const RunResult none = rt_.run(graph({database(), ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params())},
                                       {"db.database -> hull.database"}));
  EXPECT_NE(error_of(none).find("param 'model' is empty"), std::string::npos) << error_of(none);
}

TEST_F(Node, ADegenerateMeshIsAnErrorNamingTheInput) {
  const RunResult r = rt_.run(graph(
      {ibrflow::test::node("src", "test.flat"), ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params())},
      {"src.mesh -> hull.mesh"}));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(error_of(r).find("input 'mesh'"), std::string::npos) << error_of(r);
  EXPECT_NE(error_of(r).find("one plane"), std::string::npos) << error_of(r);
}

TEST_F(Node, LinkingNeitherOrBothInputsIsAnErrorNamingThePorts) {
  const RunResult neither = rt_.run(graph({ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params())}, {}));
  ASSERT_FALSE(neither.ok());
  for (const std::string w : {"'hull'", "'database'", "'mesh'", "neither"})
    EXPECT_NE(error_of(neither).find(w), std::string::npos) << error_of(neither);
  const RunResult both = rt_.run(graph({database(), ibrflow::test::node("src", "test.mesh"),
                                        ibrflow::test::node("hull", "ibr.mesh.semiconvex", small_params())},
                                       {"db.database -> hull.database", "src.mesh -> hull.mesh"}));
  ASSERT_FALSE(both.ok());
  EXPECT_NE(error_of(both).find("both are linked"), std::string::npos) << error_of(both);
}
