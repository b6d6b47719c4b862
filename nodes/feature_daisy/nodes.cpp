#include "ibrflow/feature_daisy/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgproc.hpp>

#include <chrono>

namespace ibrflow::feature_daisy {
namespace {

json options_json(const DaisyOptions& o) {
  return {{"radius", o.radius}, {"rings", o.rings}, {"ring_points", o.ring_points}, {"orientations", o.orientations}};
}

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const DaisyParams p = param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  if (scene.cameras.empty()) throw NodeError("input 'scene' has no views");
  data::FeatureSet f;
  f.kind = "daisy";
  f.options = options_json(p.daisy);
  f.channels = p.daisy.rings * p.daisy.orientations;
  if (f.channels > CV_CN_MAX)
    throw NodeError("params 'rings' x 'orientations' = " + std::to_string(f.channels) + " channels, over " +
                    std::to_string(CV_CN_MAX));
  double pixels = 0;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    ctx.check_cancel();
    const data::Camera& c = scene.cameras[i];
    cv::Mat bgr = read_input("scene", [&] { return data::read_scene_image(sa, c); });
    const int w = std::max(2, static_cast<int>(std::lround(c.width * p.scale)));
    const int h = std::max(2, static_cast<int>(std::lround(c.height * p.scale)));
    cv::resize(bgr, bgr, {w, h}, 0, 0, p.scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    data::FeatureView v;
    v.name = c.name;
    v.camera = data::camera_at_size(c, w, h);
    cv::merge(compute_layers(bgr, p.daisy).layers, v.map);
    pixels += static_cast<double>(w) * h;
    f.views.push_back(std::move(v));
    ctx.progress(static_cast<double>(i + 1) / static_cast<double>(scene.cameras.size()), "described " + c.name);
  }
  ArtifactWriter& out = ctx.output("features");
  data::write_features(out, f);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.meta()["views"] = f.views.size();
  out.meta()["seconds_per_mpixel"] = pixels > 0 ? seconds / (pixels / 1e6) : 0.0;
}

}  // namespace

const ParamTable<DaisyParams>& param_table() {
  using P = DaisyParams;
  const auto d = [](auto member) {
    return [member](P & p) -> auto& { return p.daisy.*member; };
  };
  static const auto t =
      ParamTable<P>()
          .number("scale", &P::scale, 0.05, 1.0, "fraction", "views are described at this fraction of their size")
          .number("radius", d(&DaisyOptions::radius), 1.0, 100.0, "px",
                  "radius of the outer ring, at the described size (Tola et al.: 15)")
          .number("rings", d(&DaisyOptions::rings), 1, 8, "", "rings of histograms around the centre (Q)")
          .number("ring_points", d(&DaisyOptions::ring_points), 1, 32, "", "histograms per ring (T)")
          .number("orientations", d(&DaisyOptions::orientations), 2, 32, "bins",
                  "gradient orientations per histogram (H)");
  return t;
}

std::vector<DaisyLayers> layers_of(const data::FeatureSet& f) {
  if (f.kind != "daisy") throw data::DataError("features of kind '" + f.kind + "', not 'daisy'");
  DaisyOptions o;
  try {
    o.radius = f.options.at("radius").get<double>();
    o.rings = f.options.at("rings").get<int>();
    o.ring_points = f.options.at("ring_points").get<int>();
    o.orientations = f.options.at("orientations").get<int>();
  } catch (const json::exception& e) {
    throw data::DataError("daisy features: malformed options: " + std::string(e.what()));
  }
  if (o.rings < 1 || o.orientations < 2 || o.ring_points < 1 || o.rings * o.orientations != f.channels)
    throw data::DataError("daisy features: rings x orientations is not the " + std::to_string(f.channels) +
                          " channels");
  std::vector<DaisyLayers> out;
  for (const auto& v : f.views) {
    DaisyLayers d;
    d.options = o;
    std::vector<cv::Mat> split(static_cast<std::size_t>(o.rings));
    // The map holds the rings one after the other, orientations innermost.
    cv::Mat flat = v.map.reshape(1, static_cast<int>(v.map.total()));
    for (int q = 0; q < o.rings; ++q)
      d.layers.push_back(
          flat.colRange(q * o.orientations, (q + 1) * o.orientations).clone().reshape(o.orientations, v.map.rows));
    out.push_back(std::move(d));
  }
  return out;
}

void register_feature_daisy_nodes(Registry& registry) {
  registry.add(NodeTypeBuilder("ibr.feature.daisy", 1)
                   .label("DAISY descriptors (dense)")
                   .category("depth")
                   .doc("Dense DAISY (Tola et al. 2010) for every view of a scene, at `scale` of its size: the "
                        "gradient in `orientations` directions, blurred once per ring, so a descriptor of "
                        "(1 + rings x ring_points) histograms can be sampled anywhere. Kept as those blurred "
                        "layers (rings x orientations floats per pixel), not as 200-float descriptors. "
                        "ibr.depth.errors compares them across views (thesis 5.2.1).")
                   .input("scene", DataType::Scene, "calibrated views and their images")
                   .output("features", DataType::Features, "per view: the DAISY layers (kind 'daisy')")
                   .params(param_table())
                   .run(run)
                   .build());
}

}  // namespace ibrflow::feature_daisy
