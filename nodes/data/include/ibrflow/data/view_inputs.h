// The inputs the per-view preprocessing nodes share (scene, superpixels,
// depth samples), matched view by view, and a parallel loop over the views
// that turns the algorithms' std::invalid_argument into a NodeError naming
// the view.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/data/view_merge.h"
#include "ibrflow/node.h"

#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace ibrflow::data {

struct ViewInputs {
  data::Scene scene;
  const Artifact* superpixels = nullptr;
  std::vector<data::DepthSampleView> samples;  // in superpixel-view order, from view `first`
  std::vector<int> camera;                     // scene camera of each view
  int first = 0;                               // the superpixel view of samples[0]
  std::size_t size() const { return samples.size(); }
};

// Reads ports `scene`, `superpixels`, `depth_samples`; throws NodeError when
// their views do not match by name. Keeps the views of the node's chunk
// (NodeContext::item_range), all of them when it runs whole, or `views`
// [first, last) where given (a chunk that also needs its views' neighbours).
ViewInputs read_view_inputs(NodeContext& ctx, std::optional<std::pair<int, int>> views = std::nullopt);

// The views a chunked per-view node splits: those of its `superpixels`.
int superpixel_views_of(const InputMap& inputs);

// The merge of such a node's chunks (NodeType::chunking): merge_view_sets
// over output `port` (index `index_file`), then meta[key] recomputed from
// the joined meta[key + "_per_view"] as one run sums it; from_json reads one
// view's Stats back from what to_json wrote.
template <class Stats, class FromJson, class ToJson>
void merge_per_view_node(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks,
                         const std::string& port, const std::string& index_file, const std::string& key,
                         FromJson from_json, ToJson to_json);

// Runs fn(view index, that view's segmentation) for every view on TBB,
// loading one segmentation per task; reports progress and honours cancel.
// The segmentation's label image must have its camera's size.
void for_each_view(NodeContext& ctx, const ViewInputs& in, const std::string& verb,
                   const std::function<void(int, const data::SuperpixelView&)>& fn);

// What a per-view node produces: one result and one Stats (with add()) per
// view, in view order.
template <class Out, class Stats>
struct ViewResults {
  std::vector<Out> out;
  std::vector<Stats> stats;

  Stats total() const {
    Stats t;
    for (const auto& s : stats) t.add(s);
    return t;
  }
  // meta[key] = the totals, meta[key + "_per_view"] = each view's, named.
  template <class ToJson>
  void put_meta(ArtifactWriter& w, const std::string& key, const ViewInputs& in, ToJson to_json) const {
    json per_view = json::array();
    for (std::size_t i = 0; i < stats.size(); ++i) {
      json j = to_json(stats[i]);
      j["view"] = in.samples[i].name;
      per_view.push_back(std::move(j));
    }
    w.meta()[key] = to_json(total());
    w.meta()[key + "_per_view"] = std::move(per_view);
  }
};

// for_each_view collecting fn(view index, segmentation, stats&) -> Out.
template <class Out, class Stats, class Fn>
ViewResults<Out, Stats> map_views(NodeContext& ctx, const ViewInputs& in, const std::string& verb, Fn fn) {
  ViewResults<Out, Stats> r;
  r.out.resize(in.size());
  r.stats.resize(in.size());
  for_each_view(ctx, in, verb, [&](int i, const data::SuperpixelView& v) {
    const auto ii = static_cast<std::size_t>(i);
    r.out[ii] = fn(ii, v, r.stats[ii]);
  });
  return r;
}

template <class Stats, class FromJson, class ToJson>
void merge_per_view_node(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks,
                         const std::string& port, const std::string& index_file, const std::string& key,
                         FromJson from_json, ToJson to_json) {
  ArtifactWriter& w = ctx.output(port);
  merge_view_sets(w, chunks, port, index_file);
  Stats total;
  for (const json& v : w.meta().at(key + "_per_view")) total.add(from_json(v));
  w.meta()[key] = to_json(total);
}

}  // namespace ibrflow::data
