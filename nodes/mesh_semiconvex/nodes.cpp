#include "ibrflow/mesh_semiconvex/nodes.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace ibrflow {

const ParamTable<mesh_semiconvex::SemiconvexOptions>& mesh_semiconvex::semiconvex_param_table() {
  using P = SemiconvexOptions;
  static const auto t =
      ParamTable<P>()
          .number("samples", &P::samples, 10, 1e7, "points",
                  "area-weighted points on the model's surface that the wrap is pulled onto (reference: 50000)")
          .group("Surface")
          .number("seed", &P::seed, 0, 4294967295.0, "", "random seed of the surface points")
          .group("Surface")
          .number("remesh_vertices", &P::remesh_vertices, 20, 1e6, "vertices",
                  "vertices of the uniform wrap between rounds (reference: 5000); fewer: faster, coarser")
          .group("Wrap")
          .vec("inflation", &P::inflation, 1.0, 3.0, "times",
               "the wrap is scaled about the model's centre by these before its two rounds of descent")
          .group("Wrap")
          .number("iterations", &P::iterations, 0, 1000, "steps", "gradient steps per round")
          .group("Wrap")
          .number("step", &P::step, 0.0, 1.0, "",
                  "gradient step size γ, on the model scaled to a unit bounding-box diagonal (a step moves a vertex "
                  "2 w γ of the way to its nearest surface point)")
          .group("Wrap")
          .number("weight", &P::weight, 0.0, 1000.0, "", "w: weight of the pull onto the surface against edge lengths")
          .group("Wrap")
          .number("edge_factor", &P::edge_factor, 0.1, 4.0, "mean edges",
                  "l, the edge length the energy keeps, as a multiple of the uniform wrap's mean edge")
          .group("Wrap")
          .advanced()
          .number("stop_distance", &P::stop_distance, 0.0, 10.0, "l",
                  "a vertex this close to its nearest surface point stops moving")
          .group("Wrap")
          .advanced()
          .number("final_faces", &P::final_faces, 4, 1e6, "faces",
                  "faces after the Garland-Heckbert simplification (near where a collapse would make the wrap "
                  "cross itself, edges are kept)")
          .group("Output");
  return t;
}

namespace {

using namespace mesh_semiconvex;

std::string names_of(const cad_database::Database& db) {
  std::string s;
  for (const auto& m : db.models) s += (s.empty() ? "" : ", ") + m.name;
  return s.empty() ? "no models" : s;
}

struct Source {
  data::TriMesh mesh;
  std::string what;  // for messages
  json meta;         // for the output's manifest
};

// The mesh of the input that is linked.
Source source_mesh(NodeContext& ctx) {
  const bool db = ctx.has_input("database"), mesh = ctx.has_input("mesh");
  if (db == mesh)
    throw NodeError("node '" + ctx.node_id() +
                    "' (ibr.mesh.semiconvex): link exactly one of its inputs 'database' (with param 'model') and "
                    "'mesh'; " +
                    (db ? "both are linked" : "neither is linked"));
  if (mesh) {
    const Artifact& a = ctx.input("mesh");
    if (!a.has_file("mesh.ply")) throw NodeError("input 'mesh' (" + a.dir().string() + ") has no mesh.ply");
    return {data::read_mesh_ply(a.file("mesh.ply")), "input 'mesh'", {{"input", "mesh"}}};
  }
  const cad_database::Database d = cad_database::read_database(ctx.input("database"), false);
  const auto name = ctx.param<std::string>("model");
  if (name.empty()) throw NodeError("param 'model' is empty: name a model of input 'database' (" + names_of(d) + ")");
  for (std::size_t i = 0; i < d.models.size(); ++i) {
    if (d.models[i].name != name) continue;
    const std::string rel = cad_database::mesh_file(static_cast<int>(i));
    if (!d.artifact.has_file(rel)) throw NodeError("input 'database': model '" + name + "' has no " + rel);
    return {data::read_mesh_ply(d.artifact.file(rel)),
            "model '" + name + "' of input 'database'",
            {{"input", "database"}, {"model", name}}};
  }
  throw NodeError("param 'model': input 'database' has no model '" + name + "'; it holds " + names_of(d));
}

NodeType semiconvex_node() {
  return NodeTypeBuilder("ibr.mesh.semiconvex", 1)
      .label("Semi-convex hull")
      .category("objects")
      .doc(
          "Wraps a CAD model in its semi-convex hull (Güney & Geiger 2015, thesis §4.4.5): a closed 2-manifold "
          "of sphere topology, without self-intersections, that ARAP can morph although stock car meshes are "
          "open, non-manifold soups with interior parts. The convex hull, made uniform, is inflated and pulled "
          "onto area-weighted surface points by gradient descent in two rounds, remeshed after each, then "
          "simplified (Garland-Heckbert) to final_faces. Interior parts are left out; holes and narrow gaps "
          "are spanned. "
          "Link either a model database (and name the model) or a mesh.")
      .input("database", DataType::ModelDatabase, "models (ibr.cad.database); param 'model' names the one to wrap",
             false)
      .input("mesh", DataType::Mesh, "a mesh.ply to wrap (instead of a database model)", false)
      .output("mesh", DataType::Mesh,
              "mesh.ply, in the input's frame and units; meta 'semiconvex': vertices, faces, closed, manifold, "
              "euler, self_intersects, mean/max distance to the input surface, seconds, notes")
      .param_string("model", "", "with input 'database': the name of the model to wrap")
      .params(semiconvex_param_table())
      .run([](NodeContext& ctx) {
        const SemiconvexOptions o = semiconvex_param_table().read(ctx.params());
        const Source in = source_mesh(ctx);
        const std::string& what = in.what;
        SemiconvexResult r;
        try {
          r = semiconvex_hull(in.mesh, o, [&ctx](double f, const std::string& msg) {
            ctx.check_cancel();
            ctx.progress(f, msg);
          });
        } catch (const std::invalid_argument& e) {
          throw NodeError(what + ": " + e.what());
        }
        const SemiconvexStats& s = r.stats;
        for (const auto& n : s.notes) ctx.log().warn("{}", n);
        ctx.log().info("{}: {} vertices, {} faces, closed {}, manifold {}, mean/max distance {:.4f}/{:.4f}, {:.2f} s",
                       what, s.vertices, s.faces, s.closed, s.manifold, s.mean_distance, s.max_distance, s.seconds);
        ArtifactWriter& out = ctx.output("mesh");
        data::write_mesh_ply(out.path("mesh.ply"), r.mesh);
        out.meta()["source"] = in.meta;
        out.meta()["semiconvex"] = stats_json(s);
      })
      .build();
}

}  // namespace

void register_mesh_semiconvex_nodes(Registry& registry) { registry.add(semiconvex_node()); }

}  // namespace ibrflow
