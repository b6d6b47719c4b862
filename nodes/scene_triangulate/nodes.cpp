#include "ibrflow/scene_triangulate/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <numeric>

namespace ibrflow::scene_triangulate {
namespace {

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const TriangulateParams p = param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  const std::size_t n = scene.cameras.size();
  std::vector<cv::Mat> images;
  for (const auto& c : scene.cameras) {
    ctx.check_cancel();
    images.push_back(read_input("scene", [&] { return data::read_scene_image(sa, c); }));
  }
  ArtifactWriter& out = ctx.output("scene");
  if (p.when == "no_points" && !scene.points.empty()) {
    ctx.log().info("the scene has {} points: passed through (when=always triangulates anyway)", scene.points.size());
    out.meta()["triangulated"] = false;
    out.meta()["points"] = scene.points.size();
    data::write_scene(out, std::move(scene), images);
    return;
  }
  if (n < 2) throw NodeError("input 'scene' has " + std::to_string(n) + " view(s): triangulation needs 2 or more");
  ctx.progress(0.1, "features and matches of " + std::to_string(n) + " views");
  TriangulateStats st;
  std::vector<data::ScenePoint> points =
      triangulate_scene(scene.cameras, images, p.tri, &st, [&] { return ctx.cancelled(); });
  ctx.check_cancel();
  const long features = std::accumulate(st.features.begin(), st.features.end(), 0L);
  if (points.empty())
    throw NodeError("no point of input 'scene' could be triangulated (" + std::to_string(features) + " features in " +
                    std::to_string(n) + " views, " + std::to_string(st.pairs) + " view pairs, " +
                    std::to_string(st.matches) + " matches; " + std::to_string(st.too_short) +
                    " tracks in fewer than min_track=" + std::to_string(p.tri.min_track) + " views, " +
                    std::to_string(st.rejected_angle) +
                    " seen at less than min_angle_deg): the cameras may share one centre (no baseline), "
                    "the photos may lack texture or overlap, or their poses may be wrong");
  const std::size_t before = scene.points.size();
  scene.points = std::move(points);
  scene.extra["points_source"] = "ibr.scene.triangulate";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json& m = out.meta();
  m["triangulated"] = true;
  m["points"] = scene.points.size();
  m["points_before"] = before;
  m["features_per_view"] = st.features;
  m["pairs"] = st.pairs;
  m["matches"] = st.matches;
  m["tracks"] = st.tracks;
  m["conflicting_tracks"] = st.conflicting;
  m["rejected"] = {{"too_short", st.too_short},
                   {"degenerate", st.rejected_degenerate},
                   {"reprojection", st.rejected_reprojection},
                   {"angle", st.rejected_angle}};
  m["mean_track_length"] = st.mean_track;
  m["mean_reprojection_error_px"] = st.mean_error_px;
  m["seconds"] = seconds;
  ctx.log().info("{} points from {} matches over {} view pairs (mean track {:.2f} views, {:.2f} px), {:.1f} s",
                 scene.points.size(), st.matches, st.pairs, st.mean_track, st.mean_error_px, seconds);
  data::write_scene(out, std::move(scene), images);
}

}  // namespace

const ParamTable<TriangulateParams>& param_table() {
  using P = TriangulateParams;
  const auto t = [](auto member) {
    return [member](P & p) -> auto& { return p.tri.*member; };
  };
  using O = TriangulateOptions;
  static const auto table =
      ParamTable<P>()
          .choice("when", &P::when, {{"no_points", "no_points"}, {"always", "always"}},
                  "no_points: a scene that has points passes through unchanged (a COLMAP model keeps its own); "
                  "always: its points are replaced")
          .number("max_features", t(&O::max_features), 100, 65536, "", "SIFT features per view")
          .group("Matching")
          .number("neighbours", t(&O::neighbours), 1, 64, "views", "nearest facing views each view is matched with")
          .group("Matching")
          .number("max_axis_deg", t(&O::max_axis_deg), 1.0, 180.0, "deg",
                  "views whose optical axes differ more are not matched")
          .group("Matching")
          .number("epipolar_px", t(&O::epipolar_px), 0.1, 100.0, "px",
                  "a match lies at most this far from the epipolar line of the known poses")
          .group("Matching")
          .number("max_distance", t(&O::max_distance), 0.0, 2.0, "", "largest descriptor distance (unit SIFT)")
          .group("Matching")
          .number("ratio", t(&O::ratio), 0.0, 1.0, "",
                  "best over second-best distance among a feature's epipolar candidates")
          .group("Matching")
          .number("reprojection_px", t(&O::reprojection_px), 0.1, 100.0, "px",
                  "observations reprojecting farther are dropped from their point")
          .number("min_angle_deg", t(&O::min_angle_deg), 0.0, 90.0, "deg",
                  "a point's rays must meet at this angle or more (depth from a small angle is noise)")
          .number("min_track", t(&O::min_track), 2, 64, "views",
                  "views a point must be seen in (2 cannot tell a match from a look-alike on its epipolar line)");
  return table;
}

void register_scene_triangulate_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.scene.triangulate", 1)
          .label("Triangulate points (known poses)")
          .category("scene")
          .doc("Sparse points for cameras whose poses are known but which come without points (NeRF / "
               "Instant-NGP transforms.json, rigs), as COLMAP's point_triangulator with the poses fixed: SIFT "
               "features per view, each view matched with its nearest facing neighbours along the epipolar lines "
               "the poses give (descriptor distance and ratio tests), matches chained into tracks, each "
               "triangulated (DLT + Gauss-Newton) and kept when it reprojects within reprojection_px in at least "
               "min_track views and its rays meet at min_angle_deg or more. The output is the input scene with "
               "these points and tracks (extra.points_source); a scene that has points passes through unless "
               "when=always.")
          .input("scene", DataType::Scene, "calibrated cameras and images (points optional)")
          .output("scene", DataType::Scene, "the scene with triangulated points and tracks")
          .params(param_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::scene_triangulate
