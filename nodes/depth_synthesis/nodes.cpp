#include "ibrflow/depth_synthesis/nodes.h"

#include "ibrflow/data/view_inputs.h"

#include <spdlog/spdlog.h>

namespace ibrflow {
namespace depth_synthesis {

const ParamTable<SynthesisParams>& param_table() {
  using P = SynthesisParams;
  static const auto t = ParamTable<P>()
                            .number("min_samples", &P::min_samples, 1, 100000, "samples",
                                    "real samples a superpixel needs to have depth (with min_fraction)")
                            .number("min_fraction", &P::min_fraction, 0.0, 1.0, "fraction of pixels",
                                    "real samples a superpixel needs per pixel to have depth; the larger of this "
                                    "and min_samples applies")
                            .number("candidates", &P::candidates, 1, 100000, "superpixels",
                                    "most similar superpixels with depth (by histogram) a target may borrow from")
                            .number("sources", &P::sources, 1, 1000, "superpixels",
                                    "graph-nearest candidates whose depths are interpolated")
                            .number("max_chi2", &P::max_chi2, 0.0, 6.0, "chi-squared",
                                    "histogram distance above which a superpixel is never a candidate (3 Lab "
                                    "channels, each summing to 1: 0 = identical, 6 = disjoint)")
                            .number("max_path_cost", &P::max_path_cost, 0.0, 1e9, "chi-squared",
                                    "graph distance beyond which candidates are not reached: targets with none "
                                    "nearer (sky) stay without depth")
                            .number("depth_ratio", &P::depth_ratio, 1.0, 1e6, "ratio",
                                    "when the sources' farthest/nearest median depth exceeds this, only the "
                                    "graph-nearest source is used (they straddle an occlusion)")
                            .number("samples_per_target", &P::samples_per_target, 1, 10000, "samples",
                                    "synthetic samples per filled superpixel (stratified over its pixels)")
                            .number("synthetic_weight", &P::synthetic_weight, 1e-6, 1.0, "weight",
                                    "weight of synthetic samples; real ones keep theirs")
                            .number("passes", &P::passes, 1, 100, "passes",
                                    "rounds; a later round may borrow from superpixels filled by an earlier one")
                            .number("seed", &P::seed, 0, 4294967295.0, "", "random seed of the sample positions");
  return t;
}

SynthesisParams params_from_json(const json& j) { return param_table().read(j); }

json stats_to_json(const SynthesisStats& s) {
  const double n = s.superpixels > 0 ? s.superpixels : 1;
  return {{"superpixels", s.superpixels},
          {"with_depth", s.with_depth},
          {"filled", s.filled},
          {"left", s.left},
          {"fraction_with_depth", s.with_depth / n},
          {"fraction_filled", s.filled / n},
          {"fraction_left", s.left / n},
          {"samples_added", s.samples_added},
          {"filled_per_pass", s.filled_per_pass}};
}

// One view's stats back from stats_to_json, for the merge of chunks.
SynthesisStats stats_from_json(const json& j) {
  SynthesisStats s;
  s.superpixels = j.at("superpixels").get<int>();
  s.with_depth = j.at("with_depth").get<int>();
  s.filled = j.at("filled").get<int>();
  s.left = j.at("left").get<int>();
  s.samples_added = j.at("samples_added").get<std::size_t>();
  s.filled_per_pass = j.at("filled_per_pass").get<std::vector<int>>();
  return s;
}

}  // namespace depth_synthesis

namespace {

NodeType synthesis_node() {
  return NodeTypeBuilder("ibr.depth.synthesis", 1)
      .label("Depth synthesis")
      .category("geometry")
      .doc(
          "Chaurasia et al. 2013 depth synthesis: a superpixel with too few real depth samples "
          "borrows a fronto-parallel depth from superpixels with depth that look alike (Lab "
          "histogram chi-squared distance) and are near in the superpixel graph (Dijkstra, edge "
          "cost = chi-squared distance of neighbours, so paths avoid crossing colour edges). "
          "Its depth is the inverse-path-cost weighted mean of the sources' median depths, or "
          "the nearest source's alone when they disagree; it gets a few synthetic samples at "
          "that depth. Real samples are never changed. Meta: per view and in total, the "
          "superpixels with real depth, filled and left without depth.")
      .input("scene", DataType::Scene, "the calibrated scene the segmentation belongs to")
      .input("superpixels", DataType::Superpixels, "per-view segmentation with Lab histograms and adjacency")
      .input("depth_samples", DataType::DepthSamples, "real depth samples per superpixel")
      .output("depth_samples", DataType::DepthSamples,
              "the real samples followed by the synthetic ones (flag synthetic, lower weight)")
      .params(depth_synthesis::param_table())
      .run([](NodeContext& ctx) {
        const depth_synthesis::SynthesisParams p = depth_synthesis::params_from_json(ctx.params());
        const data::ViewInputs in = data::read_view_inputs(ctx);
        const auto r = data::map_views<data::DepthSampleView, depth_synthesis::SynthesisStats>(
            ctx, in, "synthesized depth of",
            [&](std::size_t i, const data::SuperpixelView& v, depth_synthesis::SynthesisStats& st) {
              return depth_synthesis::synthesize_depth(v, in.samples[i], p, &st);
            });
        ArtifactWriter& w = ctx.output("depth_samples");
        data::write_depth_samples(w, r.out);
        r.put_meta(w, "synthesis", in, depth_synthesis::stats_to_json);
        const auto total = r.total();
        ctx.log().info("depth synthesis: {} superpixels, {} with depth, {} filled, {} left", total.superpixels,
                       total.with_depth, total.filled, total.left);
      })
      .chunked({.items = [](const InputMap& in, const json&) { return data::superpixel_views_of(in); },
                .block = 8,
                .merge =
                    [](NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
                      data::merge_per_view_node<depth_synthesis::SynthesisStats>(
                          ctx, chunks, "depth_samples", "depth_samples.json", "synthesis",
                          depth_synthesis::stats_from_json, depth_synthesis::stats_to_json);
                    },
                .doc = "views",
                .same_items_as = "superpixels"})
      .build();
}

}  // namespace

void register_depth_synthesis_nodes(Registry& registry) { registry.add(synthesis_node()); }

}  // namespace ibrflow
