#include "ibrflow/depth_correct/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_errors/errors.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/core.hpp>

#include <map>

namespace ibrflow::depth_correct {
namespace {

json stats_json(const CorrectStats& s) {
  return {{"kept", s.kept},
          {"dropped_extra_occluder", s.dropped_extra},
          {"dropped_missing_occluder", s.dropped_missing},
          {"synthetic_passed", s.passed},
          {"filled", s.filled}};
}

cv::Mat channel(const cv::Mat& m, int k) {
  cv::Mat c;
  cv::extractChannel(m, c, k);
  return c;
}

void run(NodeContext& ctx) {
  const CorrectOptions o = param_table().read(ctx.params());
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(ctx.input("scene")); });
  const std::vector<data::DepthSampleView> samples =
      read_input("depth_samples", [&] { return data::read_depth_samples(ctx.input("depth_samples")); });
  const data::FeatureSet errors = read_input("errors", [&] { return data::read_features(ctx.input("errors")); });
  if (errors.kind != "depth_errors")
    throw NodeError("input 'errors' holds features of kind '" + errors.kind +
                    "', not 'depth_errors' (link ibr.depth.errors here)");
  std::map<std::string, const data::Camera*> cameras;
  for (const auto& c : scene.cameras) cameras[c.name] = &c;
  std::map<std::string, const data::FeatureView*> labels;
  for (const auto& v : errors.views) labels[v.name] = &v;
  // The fill's depth per view and the superpixels its samples go to.
  if (o.fill != Fill::kNone && !ctx.has_input("superpixels"))
    throw NodeError("param 'fill': the new samples need input 'superpixels'");
  if (o.fill == Fill::kSearch && errors.channels < 9)
    throw NodeError(
        "param 'fill' search: input 'errors' has no search depths (ibr.depth.errors version 2 or later "
        "with search_steps > 0 writes them)");
  std::map<std::string, cv::Mat> fill_depth;
  if (o.fill == Fill::kSearch)
    for (const auto& v : errors.views) fill_depth[v.name] = channel(v.map, 6);
  if (o.fill == Fill::kRefined) {
    if (!ctx.has_input("refined")) throw NodeError("param 'fill' refined: link ibr.depth.refine to input 'refined'");
    const data::FeatureSet r = read_input("refined", [&] { return data::read_features(ctx.input("refined")); });
    if (r.kind != "refined_depth")
      throw NodeError("input 'refined' holds features of kind '" + r.kind + "', not ibr.depth.refine's");
    for (const auto& v : r.views) fill_depth[v.name] = channel(v.map, 0);
  }
  std::map<std::string, int> sp_index;
  if (o.fill != Fill::kNone)
    sp_index = read_input("superpixels", [&] { return data::superpixel_view_index(ctx.input("superpixels")); });
  const auto fill_on = [&](int label) {
    return label == depth_errors::kMissingOccluder ||
           (o.fill == Fill::kRefined && label == depth_errors::kExtraOccluder);
  };
  std::vector<data::DepthSampleView> out;
  CorrectStats total;
  json per_view = json::array();
  for (const auto& v : samples) {
    ctx.check_cancel();
    const auto c = cameras.find(v.name);
    const auto l = labels.find(v.name);
    if (c == cameras.end()) throw NodeError("input 'depth_samples' has view '" + v.name + "', which 'scene' lacks");
    if (l == labels.end()) throw NodeError("input 'errors' has no labels for view '" + v.name + "'");
    CorrectStats s;
    try {
      out.push_back(correct_samples(v, *l->second, *c->second, o, &s));
    } catch (const std::invalid_argument& e) {
      throw NodeError(std::string("input 'errors': ") + e.what());
    }
    if (o.fill != Fill::kNone) {
      const auto d = fill_depth.find(v.name);
      const auto sp = sp_index.find(v.name);
      if (d == fill_depth.end()) throw NodeError("input 'refined' has no view '" + v.name + "'");
      if (sp == sp_index.end()) throw NodeError("input 'superpixels' has no view '" + v.name + "'");
      const cv::Mat ids =
          read_input("superpixels", [&] { return data::read_superpixel_labels(ctx.input("superpixels"), sp->second); });
      if (ids.cols != c->second->width || ids.rows != c->second->height)
        throw NodeError("input 'superpixels': view '" + v.name + "' is not its camera's size");
      if (d->second.size() != l->second->map.size())
        throw NodeError("input 'refined': view '" + v.name + "' is not the size of its labels");
      std::vector<data::DepthSample> more;
      try {
        more = fill_samples(channel(l->second->map, 0), d->second, ids, fill_on);
      } catch (const std::invalid_argument& e) {
        throw NodeError(e.what());
      }
      for (auto& m : more)
        if (v.superpixels == 0 || m.superpixel < v.superpixels) out.back().samples.push_back(m), ++s.filled;
    }
    total.add(s);
    json j = stats_json(s);
    j["view"] = v.name;
    per_view.push_back(std::move(j));
  }
  ArtifactWriter& w = ctx.output("depth_samples");
  data::write_depth_samples(w, out);
  w.meta()["samples"] = stats_json(total);
  w.meta()["samples_per_view"] = per_view;
  ctx.log().info("kept {} samples, dropped {} on extra occluders and {} on missing occluders, filled {}", total.kept,
                 total.dropped_extra, total.dropped_missing, total.filled);
}

}  // namespace

const ParamTable<CorrectOptions>& param_table() {
  static const auto t =
      ParamTable<CorrectOptions>()
          .flag("drop_extra", &CorrectOptions::drop_extra,
                "remove samples on pixels labelled extra occluder (a surface that is not there)")
          .flag("drop_missing", &CorrectOptions::drop_missing,
                "remove samples on pixels labelled missing occluder (the background's depth in front of which "
                "a surface is missing)")
          .choice("fill", &CorrectOptions::fill,
                  {{"none", Fill::kNone}, {"search", Fill::kSearch}, {"refined", Fill::kRefined}},
                  "new samples on flagged pixels: none; search (missing occluders at the depth in front the "
                  "labels' search found consistent); refined (missing and extra occluders at ibr.depth.refine's "
                  "depth, input 'refined')");
  return t;
}

void register_depth_correct_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.depth.correct", 1)
          .label("Correct depth samples")
          .category("depth")
          .doc("Removes the depth samples (real ones; synthesized ones pass) that lie on pixels "
               "ibr.depth.errors labels extra occluder or missing occluder, so ibr.depth.synthesis, run "
               "on the output, fills their superpixels from similar neighbours as it fills those that "
               "never had depth (thesis 5.2). Link the samples before synthesis (ibr.depth.samples) and "
               "a second synthesis after this node; the output drops in wherever depth samples go.")
          .input("scene", DataType::Scene, "the views (their size maps samples to the labels)")
          .input("depth_samples", DataType::DepthSamples, "the samples to correct (ibr.depth.samples)")
          .input("errors", DataType::Features, "the labels (ibr.depth.errors)")
          .input("superpixels", DataType::Superpixels, "the views' superpixels: required by a fill", false)
          .input("refined", DataType::Features, "the learned refinement (ibr.depth.refine): fill 'refined'", false)
          .output("depth_samples", DataType::DepthSamples, "the samples the labels do not flag")
          .params(param_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::depth_correct
