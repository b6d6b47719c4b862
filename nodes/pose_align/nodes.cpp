#include "ibrflow/pose_align/nodes.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace ibrflow {

const ParamTable<pose_align::AlignOptions>& pose_align::param_table() {
  using P = AlignOptions;
  static const auto t =
      ParamTable<P>()
          .number("scale", &P::scale, 0.05, 1.0, "fraction",
                  "resolution of the silhouettes and edges, a fraction of the views' size; lower: faster, coarser")
          .number("rounds", &P::rounds, 1, 100, "rounds", "match <-> solve alternations at most")
          .number("solver_iterations", &P::solver_iterations, 1, 1000, "iterations", "Ceres iterations per round")
          .number("contour_step", &P::contour_step, 1, 64, "px", "spacing of the silhouette points (scaled px)")
          .number("search_px", &P::search_px, 1.0, 1000.0, "px",
                  "how far along the silhouette normal an edge is searched, each side, px of the views")
          .group("Edges")
          .number("angle_deg", &P::angle_deg, 0.0, 90.0, "deg",
                  "largest angle between an edge's gradient and the silhouette normal (thesis: 15)")
          .group("Edges")
          .number("canny_low", &P::canny_low, 0.0, 1000.0, "", "Canny's lower hysteresis threshold")
          .group("Edges")
          .number("canny_high", &P::canny_high, 0.0, 1000.0, "", "Canny's upper hysteresis threshold")
          .group("Edges")
          .flag("colour_filter", &P::colour_filter,
                "keep a match only if the fore/background colour energy (Eq. 4.5) does not rise there")
          .group("Edges")
          .number("colour_samples", &P::colour_samples, 1, 100, "px", "pixels sampled each side for that energy")
          .group("Edges")
          .enabled_if("colour_filter", {true})
          .number("histogram_bins", &P::histogram_bins, 2, 32, "bins", "colour histogram bins per channel")
          .group("Edges")
          .enabled_if("colour_filter", {true})
          .flag("vote", &P::vote, "drop matches that most other views' colour energies reject (multi-view coherence)")
          .group("Edges")
          .number("vote_band_px", &P::vote_band_px, 0.0, 100.0, "px",
                  "a view votes where the point lies this close to its own silhouette (scaled px)")
          .group("Edges")
          .enabled_if("vote", {true})
          .number("outlier_length", &P::outlier_length, 0.0, 10.0, "car lengths",
                  "MVS points farther than this from their model point are ignored (thesis: 1/5)")
          .group("3D points")
          .number("weight_3d", &P::weight_3d, 0.0, 1000.0, "", "weight of a 3D pair against an edge match")
          .group("3D points")
          .number("max_vertices", &P::max_vertices, 1, 1000000, "points",
                  "points sampled on the model surface (by area) and paired with MVS points")
          .group("3D points")
          .number("loss_px", &P::loss_px, 1e-3, 1000.0, "px", "Huber scale of every residual, px of the views")
          .flag("free_scale", &P::free_scale, "fit the model's scale too; off: rotation and translation only")
          .number("min_matches", &P::min_matches, 1, 1000000, "matches",
                  "fewer edge matches and 3D pairs: the object keeps its input pose, with a warning")
          .number("max_step_length", &P::max_step_length, 0.0, 100.0, "car lengths",
                  "a round that moves the car farther is refused (the previous pose is kept)")
          .number("max_step_deg", &P::max_step_deg, 0.0, 180.0, "deg", "or rotates it more")
          .number("converge_deg", &P::converge_deg, 0.0, 10.0, "deg", "converged when a round rotates less")
          .number("converge_length", &P::converge_length, 0.0, 1.0, "car lengths",
                  "and moves less (and rescales by less than this fraction)");
  return t;
}

data::ObjectPoses pose_align::align_objects(const data::ObjectPoses& poses, const data::Detections& det,
                                            const data::Scene& scene, const std::function<cv::Mat(int)>& image,
                                            const std::vector<data::TriMesh>& meshes,
                                            const std::vector<double>& lengths, const AlignOptions& o,
                                            const std::function<void(double, const std::string&)>& progress) {
  data::ObjectPoses out = poses;
  ObjectViews object_views(scene, image, o);
  int done = 0;
  for (auto& p : out.objects) {
    if (progress) progress(static_cast<double>(done++) / out.objects.size(), "object " + std::to_string(p.object));
    if (!p.posed) continue;
    if (p.model < 0 || p.model >= static_cast<int>(meshes.size()) ||
        meshes[static_cast<std::size_t>(p.model)].faces.empty()) {
      p.extra["align"] = {{"ok", false}, {"note", "no mesh for model " + std::to_string(p.model)}};
      continue;
    }
    const std::vector<const ViewImage*> views = object_views.of(det, p.object);
    const double length = lengths[static_cast<std::size_t>(p.model)];
    const Eigen::Vector3d centre = (p.model_to_world * Eigen::Vector4d(0, 0, 0, 1)).head<3>();
    const double reach = length * p.scale;
    std::vector<Eigen::Vector3d> near;
    for (const auto& sp : scene.points)
      if ((sp.X - centre).norm() < reach) near.push_back(sp.X);
    const AlignResult r =
        align_object(meshes[static_cast<std::size_t>(p.model)], length, p.model_to_world, views, near, o);
    json per_view = json::array();
    for (const auto& v : r.views)
      per_view.push_back({{"view", v.view},
                          {"contour", v.contour},
                          {"candidates", v.candidates},
                          {"matched", v.matched},
                          {"voted_out", v.voted_out},
                          {"pairs_3d", v.pairs_3d},
                          {"edge_rms_px", v.edge_rms_px}});
    p.extra["align"] = {{"ok", r.ok},
                        {"note", r.note},
                        {"rounds", r.rounds},
                        {"converged", r.converged},
                        {"matches", r.matches},
                        {"pairs_3d", r.pairs_3d},
                        {"edge_rms_px", r.edge_rms_px},
                        {"rms_3d", r.rms_3d},
                        {"moved_length", r.moved_length},
                        {"rotated_deg", r.rotated_deg},
                        {"views", per_view},
                        {"initial_model_to_world", data::matrix_to_json(p.model_to_world)},
                        {"initial_scale", p.scale}};
    if (!r.ok) continue;
    p.model_to_world = r.model_to_world;
    p.scale = r.scale;
    p.residual = r.edge_rms_px;
  }
  if (progress) progress(1.0, "aligned");
  return out;
}

namespace {

NodeType align_node() {
  return NodeTypeBuilder("ibr.pose.align", 1)
      .label("Multi-view CAD alignment")
      .category("objects")
      .doc(
          "Aligns each posed model to the photos (thesis §4.5.2, Eq. 4.3-4.6): its silhouette, rasterised in "
          "every view with a box of the object, is matched to Canny edges along the silhouette normal (gradient "
          "within angle_deg, colour energy of Eq. 4.5 not rising, a multi-view vote), and, once the edges have "
          "converged, points sampled on its visible surface to the scene's MVS points on their lines of view (outliers "
          "beyond outlier_length dropped); rotation "
          "(quaternion), translation and scale solved by Ceres with a Huber loss, alternating with matching until "
          "the pose stops moving. An object with too few matches keeps its input pose (extra.align.note says "
          "why).")
      .input("poses", DataType::ObjectPoses, "posed objects (ibr.pose.initial)")
      .input("detections", DataType::Detections, "the objects' boxes: the views each object is aligned in")
      .input("scene", DataType::Scene, "cameras, images and MVS points")
      .input("database", DataType::ModelDatabase, "the models' meshes")
      .output("poses", DataType::ObjectPoses,
              "the aligned poses; per object extra.align: rounds, matches, residuals, per view, the input pose")
      .params(pose_align::param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto o = pose_align::param_table().read(ctx.params());
        const data::ObjectPoses in = data::read_object_poses(ctx.input("poses"));
        int posed = 0;
        for (const auto& p : in.objects) posed += p.posed;
        data::ObjectPoses out = in;
        if (posed > 0) {
          const data::Detections det = data::read_detections(ctx.input("detections"));
          const Artifact sa = ctx.input("scene");
          const data::Scene scene = data::read_scene(sa);
          const cad_database::Database db = cad_database::read_database(ctx.input("database"), false);
          std::vector<data::TriMesh> meshes(db.models.size());
          std::vector<double> lengths(db.models.size(), 0);
          for (const auto& p : in.objects) {
            if (!p.posed || p.model < 0 || p.model >= static_cast<int>(db.models.size())) continue;
            const auto m = static_cast<std::size_t>(p.model);
            lengths[m] = db.models[m].dimensions.x();
            if (!meshes[m].faces.empty()) continue;
            const std::string rel = cad_database::mesh_file(p.model);
            if (!db.artifact.has_file(rel))
              throw NodeError("input 'database': model '" + db.models[m].name + "' has no " + rel);
            meshes[m] = data::read_mesh_ply(db.artifact.file(rel));
          }
          const auto image = [&](int c) {
            return data::read_scene_image(sa, scene.cameras[static_cast<std::size_t>(c)]);
          };
          out =
              pose_align::align_objects(in, det, scene, image, meshes, lengths, o, [&](double f, const std::string& m) {
                ctx.check_cancel();
                ctx.progress(f, m);
              });
          for (const auto& p : out.objects) {
            if (!p.posed) continue;
            const auto& a = p.extra["align"];
            if (a.value("ok", false))
              ctx.log().info(
                  "object {}: {} rounds, {} edge matches, {} 3D pairs, edge rms {:.2f} px, moved {:.3f} "
                  "lengths, rotated {:.2f} deg",
                  p.object, a.value("rounds", 0), a.value("matches", 0), a.value("pairs_3d", 0),
                  a.value("edge_rms_px", 0.0), a.value("moved_length", 0.0), a.value("rotated_deg", 0.0));
            else
              ctx.log().warn("object {} keeps its input pose: {}", p.object, a.value("note", std::string()));
          }
        }
        out.info["aligned_by"] = "ibr.pose.align";
        out.info["chain"] =
            data::chain_with(in.info, ctx.node_id(), "ibr.pose.align",
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        data::write_object_poses(ctx.output("poses"), out);
      })
      .build();
}

}  // namespace

void register_pose_align_nodes(Registry& registry) { registry.add(align_node()); }

}  // namespace ibrflow
