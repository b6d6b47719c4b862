#include "ibrflow/detect_multiview/nodes.h"

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <chrono>

namespace ibrflow {

const ParamTable<detect_multiview::GroupOptions>& detect_multiview::param_table() {
  using P = GroupOptions;
  static const auto t =
      ParamTable<P>()
          .number("merge", &P::merge, 0.01, 10.0, "object widths",
                  "box centres in 3D closer than this times the object's width are one object")
          .number("min_views", &P::min_views, 1, 1000, "views", "views an object must be detected in to be kept")
          .number("central", &P::central, 0.05, 1.0, "fraction",
                  "share of the box, around its centre, whose scene points give the object's depth")
          .number("min_points", &P::min_points, 1, 100000, "points",
                  "points a box needs for a depth; fewer: the size prior")
          .number("prior_height", &P::prior_height, 1e-6, 1e6, "scene units",
                  "car height assumed when a box has too few points (metric scenes: 1.5 m)")
          .flag("infer_missing", &P::infer_missing,
                "add a box, flagged inferred, where an object projects into a view but was not detected")
          .number("min_visible", &P::min_visible, 0.0, 1.0, "fraction",
                  "share of an inferred box that must lie inside the image");
  return t;
}

namespace {

NodeType multiview_node() {
  return NodeTypeBuilder("ibr.detect.multiview", 1)
      .label("Group detections into objects")
      .category("objects")
      .doc(
          "Per-view boxes to objects (thesis §4.4.1): each box lifted to 3D by the scene points seen in its "
          "central part (or a car-height prior), centres close relative to the object's size grouped (one box "
          "per view and object), objects seen by at least min_views views kept, and boxes added, flagged "
          "inferred, in views where an object projects but the detector missed it.")
      .input("detections", DataType::Detections, "per-view boxes (ibr.detect.cars, ibr.detect.dnn)")
      .input("scene", DataType::Scene, "the cameras and points of the same views")
      .output("detections", DataType::Detections, "the boxes with object ids, inferred boxes, and the objects")
      .params(detect_multiview::param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto o = detect_multiview::param_table().read(ctx.params());
        const data::Detections in = data::read_detections(ctx.input("detections"));
        const data::Scene scene = data::read_scene(ctx.input("scene"));
        int unmatched = 0;
        for (const auto& v : in.views) {
          bool found = false;
          for (const auto& c : scene.cameras) found = found || c.name == v.view;
          unmatched += !found;
        }
        if (unmatched)
          ctx.log().warn("{} of {} detection views name no camera of the scene: their boxes stay ungrouped", unmatched,
                         in.views.size());
        data::Detections out = detect_multiview::group_detections(in, scene, o);
        out.detector = in.detector;
        out.info["grouped_by"] = "ibr.detect.multiview";
        int inferred = 0;
        for (const auto& v : out.views)
          for (const auto& b : v.boxes) inferred += b.inferred;
        ctx.log().info("{} objects, {} inferred boxes", out.objects.size(), inferred);
        out.info["chain"] =
            data::chain_with(in.info, ctx.node_id(), "ibr.detect.multiview",
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        data::write_detections(ctx.output("detections"), out);
      })
      .build();
}

}  // namespace

void register_detect_multiview_nodes(Registry& registry) { registry.add(multiview_node()); }

}  // namespace ibrflow
