#include "ibrflow/depth_correct/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <map>

namespace ibrflow::depth_correct {
namespace {

json stats_json(const CorrectStats& s) {
  return {{"kept", s.kept},
          {"dropped_extra_occluder", s.dropped_extra},
          {"dropped_missing_occluder", s.dropped_missing},
          {"synthetic_passed", s.passed}};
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
    total.add(s);
    json j = stats_json(s);
    j["view"] = v.name;
    per_view.push_back(std::move(j));
  }
  ArtifactWriter& w = ctx.output("depth_samples");
  data::write_depth_samples(w, out);
  w.meta()["samples"] = stats_json(total);
  w.meta()["samples_per_view"] = per_view;
  ctx.log().info("kept {} samples, dropped {} on extra occluders and {} on missing occluders", total.kept,
                 total.dropped_extra, total.dropped_missing);
}

}  // namespace

const ParamTable<CorrectOptions>& param_table() {
  static const auto t =
      ParamTable<CorrectOptions>()
          .flag("drop_extra", &CorrectOptions::drop_extra,
                "remove samples on pixels labelled extra occluder (a surface that is not there)")
          .flag("drop_missing", &CorrectOptions::drop_missing,
                "remove samples on pixels labelled missing occluder (the background's depth in front of which "
                "a surface is missing)");
  return t;
}

void register_depth_correct_nodes(Registry& registry) {
  registry.add(NodeTypeBuilder("ibr.depth.correct", 1)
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
                   .output("depth_samples", DataType::DepthSamples, "the samples the labels do not flag")
                   .params(param_table())
                   .run(run)
                   .build());
}

}  // namespace ibrflow::depth_correct
