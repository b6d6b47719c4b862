#include "ibrflow/planes/nodes.h"

#include "ibrflow/data/view_inputs.h"

#include <spdlog/spdlog.h>

namespace ibrflow {
namespace planes {

const ParamTable<PlaneParams>& param_table() {
  using P = PlaneParams;
  static const auto t = ParamTable<P>()
                            .number("sphere_radius_factor", &P::sphere_radius_factor, 0.0, 100.0, "x superpixel extent",
                                    "sphere radius over the superpixel's extent at the median depth; keeps "
                                    "planes tilted up to acos(1/factor) whole; 0 disables the filter")
                            .number("ransac_iterations", &P::ransac_iterations, 1, 1000000, "minimal sets",
                                    "random 3-sample sets tried; every set when there are fewer")
                            .number("sigma", &P::sigma, 0.0, 1e6, "fraction of depth",
                                    "tau of Eq. 3.6 and the inlier distance, times the median depth")
                            .number("max_singular_ratio", &P::max_singular_ratio, 0.0, 1.0, "ratio",
                                    "planes whose smallest/middle singular value ratio is larger are unstable")
                            .number("max_grazing_deg", &P::max_grazing_deg, 0.0, 90.0, "deg",
                                    "planes whose normal is further than this from the viewing ray through the "
                                    "superpixel centroid are rejected")
                            .number("seed", &P::seed, 0, 4294967295.0, "", "random seed of the RANSAC sets")
                            .advanced();
  return t;
}

PlaneParams params_from_json(const json& j) { return param_table().read(j); }

json stats_to_json(const PlaneStats& s) {
  const double n = s.superpixels > 0 ? s.superpixels : 1;
  json rejects = json::object();
  for (std::size_t i = 1; i < s.rejects.size(); ++i)
    rejects[std::string(to_string(static_cast<Reject>(i)))] = s.rejects[i];
  return {{"superpixels", s.superpixels},  {"valid", s.valid},
          {"fronto_only", s.fronto_only},  {"none", s.none},
          {"fraction_valid", s.valid / n}, {"fraction_fronto_only", s.fronto_only / n},
          {"fraction_none", s.none / n},   {"rejected", rejects}};
}

PlaneStats stats_from_json(const json& j) {
  PlaneStats s;
  s.superpixels = j.at("superpixels").get<int>();
  s.valid = j.at("valid").get<int>();
  s.fronto_only = j.at("fronto_only").get<int>();
  s.none = j.at("none").get<int>();
  const json& r = j.at("rejected");
  for (std::size_t i = 1; i < s.rejects.size(); ++i)
    s.rejects[i] = r.value(std::string(to_string(static_cast<Reject>(i))), 0);
  return s;
}

}  // namespace planes

namespace {

NodeType planes_node() {
  return NodeTypeBuilder("ibr.geometry.planes", 1)
      .label("Superpixel planes")
      .category("geometry")
      .doc(
          "A plane per superpixel (thesis 3.3.2): samples unprojected to camera space, those "
          "outside a sphere around their weighted geometric median dropped (Eq. 3.5; weights "
          "favour samples far from the contour), RANSAC with the weighted Gaussian score "
          "(Eq. 3.6), weighted SVD refit on the inliers. A plane is valid when stable (clear "
          "smallest singular value) and not grazing; the fronto-parallel plane at the median "
          "depth is always given when there is a sample. Rows: n.X + d = 0 in the view's "
          "camera coordinates, n pointing away from the camera.")
      .input("scene", DataType::Scene, "the calibrated scene (intrinsics of each view)")
      .input("superpixels", DataType::Superpixels, "per-view segmentation")
      .input("depth_samples", DataType::DepthSamples,
             "depth samples per superpixel, real and synthetic (weights are confidences)")
      .output("planes", DataType::Planes, "per superpixel: plane, median depth, inliers, stability s3/s2, flags")
      .params(planes::param_table())
      .run([](NodeContext& ctx) {
        const planes::PlaneParams p = planes::params_from_json(ctx.params());
        const data::ViewInputs in = data::read_view_inputs(ctx);
        const auto r = data::map_views<data::PlaneView, planes::PlaneStats>(
            ctx, in, "fitted planes of", [&](std::size_t i, const data::SuperpixelView& v, planes::PlaneStats& st) {
              const auto& cam = in.scene.cameras[static_cast<std::size_t>(in.camera[i])];
              return planes::estimate_planes(v, in.samples[i], cam, p, &st);
            });
        ArtifactWriter& w = ctx.output("planes");
        data::write_planes(w, r.out);
        r.put_meta(w, "planes", in, planes::stats_to_json);
        const auto total = r.total();
        ctx.log().info("planes: {} superpixels, {} valid, {} fronto-parallel only, {} none", total.superpixels,
                       total.valid, total.fronto_only, total.none);
      })
      .chunked({.items = [](const InputMap& in, const json&) { return data::superpixel_views_of(in); },
                .block = 8,
                .merge =
                    [](NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
                      data::merge_per_view_node<planes::PlaneStats>(ctx, chunks, "planes", "planes.json", "planes",
                                                                    planes::stats_from_json, planes::stats_to_json);
                    },
                .doc = "views",
                .same_items_as = "superpixels"})
      .build();
}

}  // namespace

void register_planes_nodes(Registry& registry) { registry.add(planes_node()); }

}  // namespace ibrflow
