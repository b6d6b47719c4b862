#include "ibrflow/eval_cars/nodes.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/mesh_morph/nodes.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <spdlog/spdlog.h>

#include <memory>

namespace ibrflow {

const ParamTable<eval_cars::EvalCarsOptions>& eval_cars::param_table() {
  using P = EvalCarsOptions;
  static const auto t = ParamTable<P>().number("min_pixels", &P::min_pixels, 1, 100000000, "px",
                                               "a car with fewer visible pixels in a view is not scored there");
  return t;
}

namespace {

NodeType cars_node() {
  return NodeTypeBuilder("ibr.eval.cars", 1)
      .label("Car alignment metrics")
      .category("evaluation")
      .doc(
          "Scores the aligned cars against the scene's truth (thesis §4.5): per true car found by a multi-view "
          "object, the IoU of its model's silhouette with the car's true pixels in every view where it shows at "
          "least min_pixels, at the initial pose (extra.align.initial_model_to_world), the aligned one and, with "
          "ibr.mesh.morph "
          "linked to 'morphed', of the morphed hull; their rotation and translation errors; seconds per car of "
          "ibr.pose.align plus ibr.mesh.morph. metrics.json: cars.iou_initial, "
          "cars.iou_aligned, cars.iou_morphed, cars.morphed, cars.rotation_error_deg_{initial,aligned}_median, "
          "cars.translation_error_pct_{initial,aligned}_median, cars.aligned, cars.posed, cars.seconds_per_car; "
          "table cars_per_car.")
      .input("truth", DataType::DepthMaps, "ground truth with the cars' instance masks and poses (ibr.scene.assets)")
      .input("detections", DataType::Detections, "the multi-view objects (ibr.detect.multiview)")
      .input("poses", DataType::ObjectPoses, "aligned poses (ibr.pose.align)")
      .input("database", DataType::ModelDatabase, "the models' meshes")
      .input("morphed", DataType::ObjectPoses, "optional: the morphed meshes (ibr.mesh.morph)", false)
      .output("metrics", DataType::Metrics, "cars.* values and the per-car table")
      .params(eval_cars::param_table())
      .run([](NodeContext& ctx) {
        const auto o = eval_cars::param_table().read(ctx.params());
        eval_cars::CarsInputs in;
        const Artifact& truth = ctx.input("truth");
        in.truth = read_input("truth", [&] { return data::read_truth_objects(truth); });
        const data::Truth views = read_input("truth", [&] {
          return data::read_truth(truth, {false, false, false, true});
        });
        for (const auto& v : views.views) {
          in.cameras[v.name] = v.camera;
          if (!v.instance.empty()) in.instance[v.name] = v.instance;
        }
        in.detections = read_input("detections", [&] { return data::read_detections(ctx.input("detections")); });
        in.poses = read_input("poses", [&] { return data::read_object_poses(ctx.input("poses")); });
        if (in.poses.info.contains("chain"))
          for (const auto& n : in.poses.info["chain"])
            if (n.value("type", std::string()) == "ibr.pose.align")
              in.align_seconds = in.align_seconds.value_or(0.0) + n.value("seconds", 0.0);
        const cad_database::Database db =
            read_input("database", [&] { return cad_database::read_database(ctx.input("database"), false); });
        cad_database::MeshCache meshes(db);
        in.mesh = [&](int model) { return read_input("database", [&] { return meshes.get(model); }); };
        std::map<int, data::TriMesh> morphs;
        if (ctx.has_input("morphed")) {
          const Artifact& ma = ctx.input("morphed");
          const data::ObjectPoses mp = read_input("morphed", [&] { return data::read_object_poses(ma); });
          morphs = mesh_morph::read_morphed(ma, mp, "morphed");
          if (mp.info.contains("chain"))
            for (const auto& n : mp.info["chain"])
              if (n.value("type", std::string()) == "ibr.mesh.morph")
                in.morph_seconds = in.morph_seconds.value_or(0.0) + n.value("seconds", 0.0);
          in.morphed = [&](int object) -> const data::TriMesh* {
            const auto it = morphs.find(object);
            return it == morphs.end() ? nullptr : &it->second;
          };
        }
        if (in.instance.empty())
          throw NodeError("input 'truth' has no instance masks: a scene with placed cars (ibr.scene.assets) is needed");
        const eval_cars::CarsScore s = eval_cars::score_cars(in, o);
        ArtifactWriter& out = ctx.output("metrics");
        data::write_metrics(out, eval_cars::to_metrics(s));
        out.meta()["cars"] = eval_cars::summary_json(s);
        out.meta()["notes"] = s.notes;
        for (const auto& n : s.notes) ctx.log().info("{}", n);
        const auto show = [&](const char* k) {
          const auto v = s.value(k);
          return v ? std::to_string(*v) : std::string("undefined");
        };
        ctx.log().info("{} cars; silhouette IoU initial {}, aligned {}", s.cars.size(), show("iou_initial"),
                       show("iou_aligned"));
      })
      .build();
}

// The ablation that separates the renderer from the chain before it: the
// scene's true cars as posed objects, so a mixed render of them shows what
// substitution gives when detection, retrieval and pose are right.
NodeType true_poses_node() {
  return NodeTypeBuilder("ibr.eval.true_poses", 1)
      .label("True car poses (oracle)")
      .category("evaluation")
      .doc(
          "The synthetic scene's cars as posed objects (ObjectPoses): each true car with the database model of the "
          "same name at its true model_to_world, for an upper bound of the car chain's renders (ibr.render.mixed "
          "with car_mesh=aligned): substitution with perfect detection, retrieval and pose. A car whose model is "
          "not in the database (leave-one-out) is listed unposed. Evaluation only: it reads the truth.")
      .input("truth", DataType::DepthMaps, "ground truth with the cars' poses (ibr.scene.assets)")
      .input("database", DataType::ModelDatabase, "the models, matched to the true cars by name")
      .output("poses", DataType::ObjectPoses, "one object per true car, extra.oracle = true")
      .run([](NodeContext& ctx) {
        const data::TruthObjects t = read_input("truth", [&] { return data::read_truth_objects(ctx.input("truth")); });
        const cad_database::Database db =
            read_input("database", [&] { return cad_database::read_database(ctx.input("database"), false); });
        data::ObjectPoses out;
        out.info = {{"oracle", true}};
        int missing = 0;
        for (const auto& o : t.objects) {
          data::ObjectPose p;
          p.object = o.id;
          p.name = o.name;
          for (std::size_t m = 0; m < db.models.size(); ++m)
            if (db.models[m].name == o.name) p.model = static_cast<int>(m);
          p.posed = p.model >= 0;
          missing += !p.posed;
          p.model_to_world = o.model_to_world;
          p.scale = o.scale;
          p.extra = {{"oracle", true}};
          out.objects.push_back(std::move(p));
        }
        if (missing)
          ctx.log().warn("{} of {} true cars have no model of their name in the database: left unposed", missing,
                         t.objects.size());
        data::write_object_poses(ctx.output("poses"), out);
      })
      .build();
}

}  // namespace

void register_eval_cars_nodes(Registry& registry) {
  registry.add(cars_node());
  registry.add(true_poses_node());
}

}  // namespace ibrflow
