#include "ibrflow/pose_initial/nodes.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include <set>

namespace ibrflow {

const ParamTable<pose_initial::PoseOptions>& pose_initial::param_table() {
  using P = PoseOptions;
  static const auto t =
      ParamTable<P>()
          .flag("free_scale", &P::free_scale,
                "fit the model's scale (scenes in arbitrary units, models of other sizes); off: keep its metric "
                "size (metric scenes)")
          .number("yaw_prior_deg", &P::yaw_prior_deg, 0.1, 360.0, "deg",
                  "drift of the heading from retrieval's that costs as much as a box edge off by a box height")
          .number("loss_scale", &P::loss_scale, 1e-4, 10.0, "box heights", "robust (Cauchy) scale of box-edge errors")
          .number("cut_box_tolerance", &P::cut_box_tolerance, 0.0, 100.0, "box heights",
                  "a box cut by the border joins the fit of the whole boxes only if its free edges lie this close "
                  "to their pose")
          .number("cut_box_iou", &P::cut_box_iou, 0.0, 1.0, "IoU",
                  "and if it overlaps that pose's projection, clipped to the image, by this much")
          .number("max_iterations", &P::max_iterations, 1, 10000, "iterations", "solver iterations")
          .number("max_points", &P::max_points, 8, 100000, "vertices", "model vertices used for its projected box")
          .flag("ground", &P::ground,
                "stand each model on the scene points under it (the 10th percentile of their height within a car "
                "length)")
          .number("ground_sigma", &P::ground_sigma, 1e-4, 10.0, "model heights",
                  "how far the base may float above or sink below that ground before it costs a box edge")
          .enabled_if("ground", {true});
  return t;
}

std::vector<Eigen::Vector3d> pose_initial::subsample(const std::vector<Eigen::Vector3d>& v, int n) {
  if (static_cast<int>(v.size()) <= n) return v;
  std::set<std::size_t> keep;
  for (int k = 0; k < 3; ++k) {
    std::size_t lo = 0, hi = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i][k] < v[lo][k]) lo = i;
      if (v[i][k] > v[hi][k]) hi = i;
    }
    keep.insert(lo);
    keep.insert(hi);
  }
  const double step = static_cast<double>(v.size()) / std::max(1, n - static_cast<int>(keep.size()));
  for (double i = 0; i < static_cast<double>(v.size()) && static_cast<int>(keep.size()) < n; i += step)
    keep.insert(static_cast<std::size_t>(i));
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i : keep) out.push_back(v[i]);
  return out;
}

namespace {

NodeType pose_node() {
  return NodeTypeBuilder("ibr.pose.initial", 1)
      .label("Initial CAD pose")
      .category("objects")
      .doc(
          "Places each object's retrieved model (thesis §4.4.3, Eq. 4.1-4.2): heading from retrieval, "
          "position from the point nearest to all box-centre rays, scale from the boxes; then position, "
          "heading and scale refined (Ceres, Cauchy loss) so that the projected model's box meets every "
          "detected box, edges cut by the image border ignored. Models stand upright on the scene's up "
          "direction (the cameras' mean up).")
      .input("poses", DataType::ObjectPoses, "ranked models per object (ibr.cad.retrieve)")
      .input("detections", DataType::Detections, "the same objects' boxes (ibr.detect.multiview)")
      .input("scene", DataType::Scene, "the cameras")
      .input("database", DataType::ModelDatabase, "the models' meshes and dimensions")
      .output("poses", DataType::ObjectPoses,
              "per object: model, model_to_world (similarity from the database's model frame), scale, residual "
              "(RMS box-edge error in box heights)")
      .params(pose_initial::param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto seconds = [&] {
          return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };
        const auto o = pose_initial::param_table().read(ctx.params());
        const data::ObjectPoses in = data::read_object_poses(ctx.input("poses"));
        if (in.objects.empty()) {
          // No car, no work.
          data::ObjectPoses none = in;
          none.info["chain"] = data::chain_with(in.info, ctx.node_id(), "ibr.pose.initial", seconds());
          data::write_object_poses(ctx.output("poses"), none);
          return;
        }
        const data::Detections det = data::read_detections(ctx.input("detections"));
        const data::Scene scene = data::read_scene(ctx.input("scene"));
        const cad_database::Database db = cad_database::read_database(ctx.input("database"), false);
        // Meshes only of the models some object retrieved: no car, no reading.
        std::vector<std::vector<Eigen::Vector3d>> points(db.models.size());
        std::vector<Eigen::Vector3d> dims(db.models.size());
        for (const auto& p : in.objects) {
          if (p.model < 0 || p.model >= static_cast<int>(db.models.size())) continue;
          const auto m = static_cast<std::size_t>(p.model);
          dims[m] = db.models[m].dimensions;
          if (!points[m].empty()) continue;
          const std::string rel = cad_database::mesh_file(p.model);
          if (!db.artifact.has_file(rel))
            throw NodeError("input 'database': model '" + db.models[m].name + "' has no " + rel);
          points[m] = pose_initial::subsample(data::read_mesh_ply(db.artifact.file(rel)).vertices, o.max_points);
        }
        data::ObjectPoses out = pose_initial::pose_objects(in, det, scene, points, dims, o);
        int posed = 0;
        for (const auto& p : out.objects) {
          posed += p.posed;
          if (p.posed)
            ctx.log().info("object {}: {} at scale {:.3f}, residual {:.3f}", p.object, p.name, p.scale, p.residual);
          else
            ctx.log().warn("object {} not posed: {}", p.object,
                           p.extra.contains("pose") ? p.extra["pose"].value("note", std::string())
                                                    : p.extra.value("pose_note", std::string()));
        }
        out.info["posed_by"] = "ibr.pose.initial";
        ctx.log().info("{} of {} objects posed", posed, out.objects.size());
        out.info["chain"] = data::chain_with(in.info, ctx.node_id(), "ibr.pose.initial", seconds());
        data::write_object_poses(ctx.output("poses"), out);
      })
      .build();
}

}  // namespace

void register_pose_initial_nodes(Registry& registry) { registry.add(pose_node()); }

}  // namespace ibrflow
