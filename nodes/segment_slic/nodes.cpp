#include "ibrflow/segment_slic/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/segment_slic/slic.h"
#include "ibrflow/data/view_batches.h"
#include "ibrflow/data/view_merge.h"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace ibrflow {

const ParamTable<segment_slic::SlicParams>& segment_slic::param_table() {
  using P = SlicParams;
  static const auto t =
      ParamTable<P>()
          .choice("algorithm", &P::algorithm,
                  {{"slic", SlicAlgorithm::Slic}, {"slico", SlicAlgorithm::Slico}, {"mslic", SlicAlgorithm::Mslic}},
                  "slic: fixed compactness 'ruler'; slico: compactness adapted per superpixel; "
                  "mslic: manifold SLIC, content-sensitive sizes (falls back to slico on images "
                  "under 3 grid steps across)")
          .choice("mode", &P::by_size, {{"count", false}, {"size", true}},
                  "count: grid step S = sqrt(pixels / count); size: S = region_size")
          .number("count", &P::count, 1, 100'000'000, "superpixels",
                  "target superpixels per image (mode = count); more than the pixels gives one "
                  "per pixel")
          .enabled_if("mode", {"count"})
          .number("region_size", &P::region_size, 1, 100'000, "px",
                  "grid step S (mode = size); clamped to the image's shorter side")
          .enabled_if("mode", {"size"})
          .number("ruler", &P::ruler, 0.01, 1000.0, "Lab units",
                  "compactness m: colour distance that equals one grid step in space "
                  "(slic, mslic)")
          .enabled_if("algorithm", {"slic", "mslic"})
          .number("iterations", &P::iterations, 1, 100, "iterations", "SLIC assignment/update rounds")
          .number("min_size_percent", &P::min_size_percent, 0, 100, "%",
                  "segments smaller than this share of the mean superpixel size are merged "
                  "into a neighbour; 0 skips the connectivity pass (superpixels may then be "
                  "disconnected)")
          .advanced()
          .flag("blur", &P::blur, "3x3 Gaussian blur before segmenting (features use the unblurred image)")
          .advanced()
          .number("hist_bins", &P::hist_bins, 1, 256, "bins", "histogram bins per Lab channel")
          .advanced();
  return t;
}

namespace {

using namespace ibrflow::segment_slic;

SlicParams params_of(const NodeContext& ctx) { return segment_slic::param_table().read(ctx.params()); }

struct Segmented {
  data::SuperpixelView view;
  cv::Mat overlay;
  int region_size = 0;
};

// SLIC's time grows with the pixels (8000 x 6000 takes minutes per view on
// two cores), so an oversized capture is refused before any image is read.
void check_sizes(const data::Scene& scene, double max_megapixels) {
  for (const auto& c : scene.cameras) {
    const double mp = static_cast<double>(c.width) * static_cast<double>(c.height) / 1e6;
    if (mp > max_megapixels)
      throw NodeError("view '" + c.name + "' is " + std::to_string(c.width) + "x" + std::to_string(c.height) + " (" +
                      fmt::format("{:.1f}", mp) + " MPixel), over the limit of " + fmt::format("{:g}", max_megapixels) +
                      " MPixel set by 'max_megapixels'; downscale the views first "
                      "(ibr.image.resize) or raise the limit");
  }
}

void run_slic(NodeContext& ctx) {
  const Artifact& in = ctx.input("scene");
  const data::Scene scene = data::read_scene(in, {.points = false});
  check_sizes(scene, ctx.param<double>("max_megapixels"));
  const SlicParams p = params_of(ctx);
  data::SuperpixelWriter out(ctx.output("superpixels"));
  const auto range = ctx.item_range(static_cast<int>(scene.cameras.size()));
  const int views = range.second - range.first;
  json counts = json::array(), steps = json::array();
  long long total = 0;
  data::for_each_view_batched<Segmented>(
      ctx, range, "segmented",
      [&](int i) {
        const data::Camera& cam = scene.cameras[static_cast<std::size_t>(i)];
        const cv::Mat image = data::read_scene_image(in, cam);
        Segmented s;
        s.region_size = slic_region_size(image.size(), p);
        s.view = segment(image, p);
        s.view.name = cam.name;
        s.overlay = boundary_overlay(image, s.view.labels);
        return s;
      },
      [&](int i, Segmented s) {
        const auto k = static_cast<long long>(s.view.superpixels.size());
        ctx.log().info("view {} '{}': {} superpixels (grid step {} px)", i, s.view.name, k, s.region_size);
        out.add(s.view, s.overlay);
        counts.push_back(k);
        steps.push_back(s.region_size);
        total += k;
      });
  out.finish();
  json& meta = ctx.output("superpixels").meta();
  meta["algorithm"] = std::string(to_string(p.algorithm));
  meta["superpixels_per_view"] = counts;
  meta["region_size_px"] = steps;
  meta["mean_superpixels_per_view"] = views > 0 ? static_cast<double>(total) / views : 0.0;
}

NodeType slic_node() {
  return NodeTypeBuilder("ibr.segment.slic", 1)
      .label("SLIC superpixels")
      .category("selective")
      .doc(
          "Oversegments every view with OpenCV's SLIC (8-bit CIE-Lab, optional 3x3 blur), "
          "enforces connectivity and renumbers superpixels 0..K-1. Per superpixel: pixel "
          "count, centroid, bounding box, mean Lab colour, 1-D Lab histograms (each summing "
          "to 1) and 4-neighbour adjacency. Also writes NNNN.boundaries.png per view. The "
          "thesis used 1-3k superpixels per Mpixel.")
      .input("scene", DataType::Scene, "calibrated views whose images are segmented")
      .output("superpixels", DataType::Superpixels,
              "label map + features per view; meta: superpixels_per_view, region_size_px")
      .params(segment_slic::param_table())
      .param_float("max_megapixels", 40.0, 0.0, 1000.0, "MPixel",
                   "views larger than this are refused before segmenting (SLIC time grows "
                   "with the pixels)")
      .run(run_slic)
      .chunked(
          {.items =
               [](const InputMap& in, const json&) {
                 return static_cast<int>(data::read_scene(*in.at("scene").front(), {.points = false}).cameras.size());
               },
           .block = 8,
           .merge =
               [](NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
                 ArtifactWriter& w = ctx.output("superpixels");
                 data::merge_view_sets(w, chunks, "superpixels", "superpixels.json");
                 const long long views = w.meta().at("views").get<long long>();
                 w.meta()["mean_superpixels_per_view"] =
                     views > 0
                         ? static_cast<double>(w.meta().at("superpixels").get<long long>()) / static_cast<double>(views)
                         : 0.0;
               },
           .doc = "views"})
      .build();
}

}  // namespace

void register_segment_slic_nodes(Registry& registry) { registry.add(slic_node()); }

}  // namespace ibrflow
