#include "ibrflow/mesh_morph/nodes.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/mesh_semiconvex/nodes.h"
#include "ibrflow/read_input.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <map>

namespace ibrflow {

const ParamTable<mesh_morph::MorphNodeOptions>& mesh_morph::param_table() {
  using P = MorphNodeOptions;
  const auto m = [](auto member) {
    return [member](P & o) -> auto& { return o.morph.*member; };
  };
  static const auto t =
      ParamTable<P>()
          .number("rounds", m(&MorphOptions::rounds), 1, 100, "rounds", "match <-> deform alternations")
          .number("scale", m(&MorphOptions::scale), 0.05, 1.0, "fraction",
                  "resolution of the silhouettes and edges, a fraction of the views' size")
          .number("contour_step", m(&MorphOptions::contour_step), 1, 64, "px",
                  "spacing of the silhouette points (scaled px)")
          .number("search_px", m(&MorphOptions::search_px), 1.0, 1000.0, "px",
                  "how far along the silhouette normal an edge is searched, each side, px of the views")
          .number("angle_deg", m(&MorphOptions::angle_deg), 0.0, 90.0, "deg",
                  "largest angle between an edge's gradient and the silhouette normal")
          .number("canny_low", m(&MorphOptions::canny_low), 0.0, 1000.0, "", "Canny's lower threshold")
          .number("canny_high", m(&MorphOptions::canny_high), 0.0, 1000.0, "", "Canny's upper threshold")
          .number("max_move", m(&MorphOptions::max_move), 0.0, 10.0, "car lengths",
                  "a vertex target farther than this from the vertex is dropped")
          .number("stiffness", m(&MorphOptions::stiffness), 1e-6, 1e6, "",
                  "pull of a matched vertex to its target against the hull's rigidity (ARAP)")
          .number("arap_iterations", m(&MorphOptions::arap_iterations), 1, 1000, "iterations",
                  "ARAP local/global iterations per round")
          .embed(
              mesh_semiconvex::semiconvex_param_table(), [](P & o) -> auto& { return o.hull; }, "hull_",
              "Semi-convex hull");
  return t;
}

std::string mesh_morph::morphed_file(int id) {
  char b[48];
  std::snprintf(b, sizeof b, "morphed/object_%03d.ply", id);
  return b;
}

std::map<int, data::TriMesh> mesh_morph::read_morphed(const Artifact& a, const data::ObjectPoses& poses,
                                                      const char* port) {
  std::map<int, data::TriMesh> out;
  for (const auto& p : poses.objects) {
    if (!p.extra.contains("morph") || !p.extra["morph"].value("ok", false)) continue;
    const std::string rel = p.extra["morph"].value("mesh", std::string());
    if (!a.has_file(rel))
      throw NodeError(std::string("input '") + port + "': object " + std::to_string(p.object) +
                      " names no morphed mesh file '" + rel + "'");
    out.emplace(p.object, read_input(port, [&] { return data::read_mesh_ply(a.file(rel)); }));
  }
  return out;
}

namespace {

NodeType morph_node() {
  return NodeTypeBuilder("ibr.mesh.morph", 1)
      .label("CAD model morph (ARAP)")
      .category("objects")
      .doc(
          "Morphs each aligned model onto the photos (thesis §4.6.2): its semi-convex hull (Güney & Geiger 2015, "
          "params hull_*), posed, is matched silhouette-to-edges in every view with a box of the object; each "
          "match moves the nearest hull vertex onto the matched pixel's line of view at its own depth, and the "
          "rest of the hull follows as rigidly as possible (ARAP, Sorkine & Alexa 2007). The morphed meshes "
          "(world frame) are files of the output, named by each object's extra.morph.mesh; an object without "
          "matches keeps the posed hull, with a warning.")
      .input("poses", DataType::ObjectPoses, "aligned poses (ibr.pose.align)")
      .input("detections", DataType::Detections, "the objects' boxes: the views each object is morphed in")
      .input("scene", DataType::Scene, "cameras and images")
      .input("database", DataType::ModelDatabase, "the models' meshes")
      .output("poses", DataType::ObjectPoses,
              "the poses, unchanged, with per object extra.morph (mesh file, matches, moves, hull stats)")
      .params(mesh_morph::param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto o = mesh_morph::param_table().read(ctx.params());
        data::ObjectPoses out = data::read_object_poses(ctx.input("poses"));
        ArtifactWriter& w = ctx.output("poses");
        int posed = 0;
        for (const auto& p : out.objects) posed += p.posed;
        if (posed > 0) {
          const data::Detections det = data::read_detections(ctx.input("detections"));
          const Artifact sa = ctx.input("scene");
          const data::Scene scene = data::read_scene(sa);
          const cad_database::Database db = cad_database::read_database(ctx.input("database"), false);
          pose_align::ObjectViews object_views(
              scene, [&](int c) { return data::read_scene_image(sa, scene.cameras[static_cast<std::size_t>(c)]); },
              mesh_morph::matching(o.morph));
          std::map<int, mesh_semiconvex::SemiconvexResult> hulls;  // by model: two cars of one model share it
          int done = 0;
          for (auto& p : out.objects) {
            ctx.check_cancel();
            ctx.progress(static_cast<double>(done++) / out.objects.size(), "object " + std::to_string(p.object));
            if (!p.posed || p.model < 0 || p.model >= static_cast<int>(db.models.size())) continue;
            auto h = hulls.find(p.model);
            if (h == hulls.end()) {
              const std::string rel = cad_database::mesh_file(p.model);
              if (!db.artifact.has_file(rel))
                throw NodeError("input 'database': model '" + db.models[static_cast<std::size_t>(p.model)].name +
                                "' has no " + rel);
              try {
                h = hulls
                        .emplace(p.model,
                                 mesh_semiconvex::semiconvex_hull(data::read_mesh_ply(db.artifact.file(rel)), o.hull))
                        .first;
              } catch (const std::invalid_argument& e) {
                ctx.log().warn("object {}: no hull of model '{}': {}", p.object,
                               db.models[static_cast<std::size_t>(p.model)].name, e.what());
                p.extra["morph"] = {{"ok", false}, {"note", std::string("no hull: ") + e.what()}};
                continue;
              }
            }
            const std::vector<const pose_align::ViewImage*> views = object_views.of(det, p.object);
            const double length = db.models[static_cast<std::size_t>(p.model)].dimensions.x() * p.scale;
            const mesh_morph::MorphResult r = mesh_morph::morph_object(h->second.mesh, p.model_to_world, length, views,
                                                                       o.morph, [&] { ctx.check_cancel(); });
            const std::string rel = mesh_morph::morphed_file(p.object);
            data::write_mesh_ply(w.path(rel), r.mesh);
            p.extra["morph"] = {{"ok", r.ok},
                                {"note", r.note},
                                {"mesh", rel},
                                {"rounds", r.rounds},
                                {"matches", r.matches},
                                {"constrained", r.constrained},
                                {"mean_move", r.mean_move},
                                {"max_move", r.max_move},
                                {"views", views.size()},
                                {"hull", mesh_semiconvex::stats_json(h->second.stats)}};
            if (r.ok)
              ctx.log().info("object {}: {} matches move {} hull vertices, mean {:.3f}, max {:.3f}", p.object,
                             r.matches, r.constrained, r.mean_move, r.max_move);
            else
              ctx.log().warn("object {} keeps its posed hull: {}", p.object, r.note);
          }
        }
        out.info["morphed_by"] = "ibr.mesh.morph";
        out.info["chain"] =
            data::chain_with(out.info, ctx.node_id(), "ibr.mesh.morph",
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        data::write_object_poses(w, out);
      })
      .build();
}

}  // namespace

void register_mesh_morph_nodes(Registry& registry) { registry.add(morph_node()); }

}  // namespace ibrflow
