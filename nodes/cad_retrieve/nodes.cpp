#include "ibrflow/cad_retrieve/nodes.h"

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace ibrflow {

const ParamTable<cad_retrieve::RetrieveOptions>& cad_retrieve::param_table() {
  using P = RetrieveOptions;
  static const auto t =
      ParamTable<P>()
          .choice("whiten", &P::whiten, {{"none", "none"}, {"mean", "mean"}, {"lda", "lda"}},
                  "descriptor normalisation: cosine of HOG, the database's mean removed, or whitened by its "
                  "shrunk covariance (Aubry et al. 2014; slower: an eigen-decomposition per run)")
          .number("shrinkage", &P::shrinkage, 0.0, 1.0, "fraction", "lda: share of the diagonal in the covariance")
          .enabled_if("whiten", {"lda"})
          .flag("constrain_azimuth", &P::constrain_azimuth,
                "sum the views' scores under one heading of the model (their azimuths differ as the cameras do); "
                "off: each view's best render, summed")
          .number("yaw_steps", &P::yaw_steps, 4, 3600, "headings", "headings tried (180: every 2 deg)")
          .enabled_if("constrain_azimuth", {true})
          .flag("use_inferred", &P::use_inferred, "boxes inferred by ibr.detect.multiview vote too")
          .number("top", &P::top, 1, 1000, "models", "ranked models kept per object");
  return t;
}

namespace {

NodeType retrieve_node() {
  return NodeTypeBuilder("ibr.cad.retrieve", 1)
      .label("Retrieve CAD models")
      .category("objects")
      .doc(
          "Ranks the database's models for every multi-view object (thesis §4.4.2): each view's crop "
          "described by the database's HOG shape descriptor, compared with every render, and the views' "
          "scores summed under one heading of the model, the views' azimuths and elevations around the "
          "object being known from the cameras. Output: ranked models with scores, the heading, and per "
          "view the matched viewpoint.")
      .input("detections", DataType::Detections, "boxes grouped into objects (ibr.detect.multiview)")
      .input("scene", DataType::Scene, "the views' cameras and images")
      .input("database", DataType::ModelDatabase, "the CAD models (ibr.cad.database)")
      .output("poses", DataType::ObjectPoses, "per object: ranked models, heading (extra.yaw_deg), matched viewpoints")
      .params(cad_retrieve::param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto o = cad_retrieve::param_table().read(ctx.params());
        const auto seconds = [&] {
          return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };
        const data::Detections det = data::read_detections(ctx.input("detections"));
        if (det.objects.empty()) {
          for (const auto& v : det.views)
            if (!v.boxes.empty()) {
              ctx.log().warn("the detections have boxes but no objects: group them with ibr.detect.multiview first");
              break;
            }
          // No car, no work: neither the database nor an image is read.
          data::ObjectPoses none;
          none.info = {{"note", "no object to retrieve"}};
          none.info["chain"] = data::chain_with(det.info, ctx.node_id(), "ibr.cad.retrieve", seconds());
          data::write_object_poses(ctx.output("poses"), none);
          return;
        }
        const Artifact& sa = ctx.input("scene");
        const data::Scene scene = data::read_scene(sa);
        const cad_database::Database db = cad_database::read_database(ctx.input("database"));
        // Images only of views an object is seen in: a scene without cars reads none.
        std::vector<cv::Mat> images(scene.cameras.size());
        for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
          bool needed = false;
          for (const auto& v : det.views)
            if (v.view == scene.cameras[i].name)
              for (const auto& b : v.boxes) needed = needed || b.object >= 0;
          if (needed) images[i] = data::read_scene_image(sa, scene.cameras[i]);
        }
        data::ObjectPoses out;
        try {
          out = cad_retrieve::retrieve(det, scene, images, db, o);
        } catch (const std::invalid_argument& e) {
          throw NodeError(std::string("input 'database': ") + e.what());
        }
        for (const auto& p : out.objects)
          if (!p.ranked.empty())
            ctx.log().info("object {}: {} ({:.3f}), heading {:.0f} deg over {} views", p.object, p.ranked[0].name,
                           p.ranked[0].score, p.extra.value("yaw_deg", 0.0), p.views.size());
        out.info["chain"] = data::chain_with(det.info, ctx.node_id(), "ibr.cad.retrieve", seconds());
        data::write_object_poses(ctx.output("poses"), out);
      })
      .build();
}

}  // namespace

void register_cad_retrieve_nodes(Registry& registry) { registry.add(retrieve_node()); }

}  // namespace ibrflow
