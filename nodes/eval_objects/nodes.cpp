// ibr.eval.objects: reads the chain's artifacts and the truth, scores them
// (score.h) and writes the metrics with a crop per car for the report.
#include "ibrflow/eval_objects/nodes.h"

#include "crops.h"
#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

namespace ibrflow::eval_objects {
namespace {

// The database viewpoint the chain matched in `view`, else its best-scored match, else the first.
int render_viewpoint(const data::ObjectPose& p, const std::string& view) {
  const data::ObjectViewMatch* best = nullptr;
  for (const auto& m : p.views) {
    if (m.view == view && m.viewpoint >= 0) return m.viewpoint;
    if (m.viewpoint >= 0 && (!best || m.score > best->score)) best = &m;
  }
  return best ? best->viewpoint : 0;
}

cv::Mat model_render(const cad_database::Database& db, const data::ObjectPose& p, const std::string& view,
                     spdlog::logger& log) {
  int model = p.model;
  if (model < 0 && !p.ranked.empty()) model = p.ranked.front().model;
  const int vp = render_viewpoint(p, view);
  if (model < 0 || static_cast<std::size_t>(model) >= db.models.size() || vp < 0 ||
      static_cast<std::size_t>(vp) >= db.views.size())
    return {};
  try {
    const cv::Mat c = db.colour(model, vp);
    const cv::Rect r = db.mask_box(model, vp) & cv::Rect(0, 0, c.cols, c.rows);
    return r.area() > 0 ? c(r).clone() : c;
  } catch (const std::exception& e) {
    log.warn("no render of model {} viewpoint {} for the crop: {}", model, vp, e.what());
    return {};
  }
}

void run_objects(NodeContext& ctx) {
  const EvalObjectsOptions o = objects_params().read(ctx.params());
  const Artifact& truth = ctx.input("truth");
  const Artifact& detections = ctx.input("detections");
  ScoreInputs in;
  in.truth = read_input("truth", [&] { return data::read_truth_objects(truth); });
  const data::Truth views = read_input("truth", [&] { return data::read_truth(truth, {false, false, false, false}); });
  for (const auto& v : views.views) in.cameras[v.name] = v.camera;
  in.detections = read_input("detections", [&] { return data::read_detections(detections); });
  std::vector<const Artifact*> chain{&detections};
  if (ctx.has_input("poses")) {
    in.poses = read_input("poses", [&] { return data::read_object_poses(ctx.input("poses")); });
    chain.push_back(&ctx.input("poses"));
  }
  std::optional<cad_database::Database> db;
  std::optional<cad_database::MeshCache> meshes;
  if (ctx.has_input("database")) {
    db = read_input("database", [&] { return cad_database::read_database(ctx.input("database"), false); });
    in.models.emplace();
    for (const auto& m : db->models) in.models->push_back({m.index, m.name, m.dimensions});
    meshes.emplace(*db);
    in.mesh = [&](int model) -> const std::vector<Eigen::Vector3d>* {
      const data::TriMesh* m = read_input("database", [&] { return meshes->get(model); });
      return m ? &m->vertices : nullptr;
    };
  }
  ctx.progress(0.2, "read the chain's outputs");
  ObjectsScore s = score_objects(in, o);
  const json& recorded = in.poses && in.poses->info.contains("chain") ? in.poses->info["chain"]
                         : in.detections.info.contains("chain")       ? in.detections.info["chain"]
                                                                      : json();
  const ChainTime t = chain_time(chain, recorded);
  set_seconds(s, t);
  ctx.progress(0.5, "scored " + std::to_string(s.cars.size()) + " cars");

  ArtifactWriter& out = ctx.output("metrics");
  std::map<int, std::string> crops;
  if (o.crop_height > 0 && ctx.has_input("scene")) {
    const Artifact& sa = ctx.input("scene");
    const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
    for (const auto& c : s.cars) {
      ctx.check_cancel();
      const auto cam = std::find_if(scene.cameras.begin(), scene.cameras.end(),
                                    [&](const data::Camera& k) { return k.name == c.best_view; });
      if (c.best_view.empty() || cam == scene.cameras.end()) continue;
      const cv::Mat photo = read_input("scene", [&] { return data::read_scene_image(sa, *cam); });
      cv::Mat render;
      std::vector<cv::Point2f> outline;
      if (db && c.pose) {
        render = model_render(*db, *c.pose, c.best_view, ctx.log());
        const auto truth_cam = in.cameras.find(c.best_view);
        if (const auto* v = c.pose->posed && c.pose->model >= 0 ? in.mesh(c.pose->model) : nullptr;
            v && truth_cam != in.cameras.end())
          outline = projected_outline(*v, c.pose->model_to_world, truth_cam->second);
      }
      const cv::Mat crop = car_crop(photo, c.true_box, c.detected_box, render, outline, o.crop_height);
      if (crop.empty()) continue;
      const std::string rel = "objects/car_" + std::to_string(c.car) + ".png";
      if (!cv::imwrite(out.path(rel).string(), crop)) throw NodeError("cannot write " + (out.dir() / rel).string());
      crops[c.car] = rel;
    }
  }
  data::write_metrics(out, to_metrics(s, t, crops));
  out.meta()["objects"] = summary_json(s);
  out.meta()["notes"] = s.notes;
  for (const auto& n : s.notes) ctx.log().info("{}", n);
  ctx.log().info("{} cars, {} found; AP50 {}", s.value("cars").value_or(0), s.value("found").value_or(0),
                 s.value("detection_ap50") ? std::to_string(*s.value("detection_ap50")) : std::string("undefined"));
}

}  // namespace

const ParamTable<EvalObjectsOptions>& objects_params() {
  using P = EvalObjectsOptions;
  static const auto t =
      ParamTable<P>()
          .number("iou", &P::iou, 0.01, 1.0, "fraction", "box overlap (intersection over union) of a match; VOC: 0.5")
          .choice("box", &P::box, {{"visible", "visible"}, {"amodal", "amodal"}},
                  "the true box detections are matched to: the visible pixels' or the whole projected car's")
          .number("min_pixels", &P::min_pixels, 0, 1 << 30, "px",
                  "a true car with fewer visible pixels in a view is ignored there (VOC 'difficult')")
          .number("min_height_px", &P::min_height_px, 0.0, 1e5, "px",
                  "a true car whose visible box is lower is ignored in that view")
          .number("crop_height", &P::crop_height, 0, 1024, "px",
                  "height of the per-car crops for the report; 0 writes none");
  return t;
}

NodeType objects_node() {
  return NodeTypeBuilder("ibr.eval.objects", 1)
      .label("Object chain evaluation")
      .category("eval")
      .doc(
          "Scores the car chain (thesis ch. 4) against a synthetic scene's ground truth. metrics.json values "
          "objects.<key>: detection_ap50 (VOC all-point AP at IoU >= iou over all listed views pooled; small "
          "or hidden cars ignored), detection_precision, detection_recall (all given boxes), "
          "inferred_precision (boxes the multi-view reasoning added, not in AP), retrieval_top1 / "
          "retrieval_top5 (share of found cars whose true model is the first / among the first five "
          "ranked; with a database only cars whose model is in it), retrieval_dims_error_pct / "
          "retrieval_dims_within10 (cars whose model is not in the database: the retrieved model's worst "
          "l/w/h error and the share within 10 %), rotation_error_deg_median / _mean, rotation_flip_share "
          "(> 150 deg), translation_error_pct_median (of the true length), scale_error_pct_median, "
          "posed_box_iou_mean (projected database mesh vs the true amodal box, per view), cars (true cars "
          "that count in a listed view), found (claimed by a multi-view object), seconds (wall time of the "
          "branch from the detector to the poses, as the nodes record it in info.chain, else of the producers "
          "of detections and poses; the database and the detector's training are built once for all scenes "
          "and not counted). Undefined figures are left out and null in "
          "meta 'objects' with a reason in meta 'notes'. Tables objects_per_view, objects_per_car, "
          "objects_timing; crops objects/car_K.png when the scene is linked.")
      .input("truth", DataType::DepthMaps, "the ground truth with objects (ibr.scene.assets 'truth')")
      .input("detections", DataType::Detections, "the boxes and multi-view objects to score")
      .input("poses", DataType::ObjectPoses, "optional: retrieved and posed models", false)
      .input("database", DataType::ModelDatabase,
             "optional: the model database (names, dimensions and meshes of retrieved models)", false)
      .input("scene", DataType::Scene, "optional: the views' photos, for the per-car crops", false)
      .output("metrics", DataType::Metrics, "metrics.json, objects/car_K.png")
      .params(objects_params())
      .run(run_objects)
      .build();
}

}  // namespace ibrflow::eval_objects

namespace ibrflow {
void register_eval_objects_nodes(Registry& registry) { registry.add(eval_objects::objects_node()); }
}  // namespace ibrflow
