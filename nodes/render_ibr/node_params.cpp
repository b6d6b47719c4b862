#include "ibrflow/render_ibr/node_params.h"

#include <array>
#include <cctype>

namespace ibrflow::render_ibr {
namespace {

using P = NodeParams;

bool is_selective(RenderMethod m) { return m == RenderMethod::Selective; }
bool is_ulr(RenderMethod m) { return m == RenderMethod::ULR; }

// One method's params, or (nullopt) the union of every method's without the
// timing ones, each method-specific param enabled_if the `method` param of
// ibr.render.path names a method it applies to.
ParamTable<P> make_table(std::optional<RenderMethod> method) {
  const auto applies = [&](bool (*pred)(RenderMethod)) { return !method || pred(*method); };
  ParamTable<P> t;
  const auto only_for = [&](bool (*pred)(RenderMethod)) {
    if (method) return;
    std::vector<json> names;
    for (RenderMethod m : kRenderMethods)
      if (pred(m)) names.emplace_back(std::string(to_string(m)));
    t.enabled_if("method", std::move(names));
  };
  t.number(
       "views", [](P& p) -> int& { return p.options.views; }, 1, 16, "views",
       "source views blended per frame (k nearest)")
      .number(
          "expand_px", [](P& p) -> double& { return p.options.warp.expand_px; }, 0.0, 8.0, "px",
          "crack-filling ring drawn around each superpixel; 0 draws superpixels only")
      .number(
          "ring_weight", [](P& p) -> double& { return p.options.ring_weight; }, 0.0, 1.0, "x core weight",
          "blend weight of ring fragments relative to the superpixel's own pixels")
      .number(
          "synthetic_blend", [](P& p) -> double& { return p.options.synthetic_blend; }, 0.0, 1.0, "weight",
          "blend weight of superpixels whose depth was synthesized only")
      .number(
          "depth_epsilon", [](P& p) -> double& { return p.options.depth_epsilon; }, 0.0, 100.0, "fraction of depth",
          "soft z-test: layers within this relative depth of the front-most are blended "
          "(ULR: tolerance of the occlusion test)")
      .number(
          "front_trust", [](P& p) -> double& { return p.options.front_trust; }, 0.0, 1.0, "fraction of weight",
          "a layer defines the front of the soft z-test only if its blend weight is at "
          "least this fraction of the pixel's largest, so rings, synthetic-only "
          "superpixels and less probable labels never hide better supported surfaces "
          "(0: the plain front-most layer; ULR ignores it)")
      .flag(
          "hole_fill", [](P& p) -> bool& { return p.options.hole_fill; },
          "fill uncovered pixels by a GPU membrane (Poisson) solve");
  if (applies(uses_solver)) {
    t.choice("solver", &P::solver, {{"per_frame", warp::Solver::PerFrame}, {"prefactored", warp::Solver::Prefactored}},
             "SWARP least squares: per_frame assembles and factors every superpixel's system "
             "each frame (the paper, and so the thesis' SWARP-vs-Selective comparison); "
             "prefactored factors once and only back-substitutes per frame")
        .group("SWARP");
    only_for(uses_solver);
    t.number(
         "grid", [](P& p) -> int& { return p.options.warp.grid; }, 2, warp::kMaxGrid, "vertices per side",
         "SWARP mesh resolution")
        .group("SWARP");
    only_for(uses_solver);
    t.number(
         "shape_weight", [](P& p) -> double& { return p.options.warp.shape_weight; }, 0.0, 1e6, "weight",
         "lambda_s of the shape-preserving term")
        .group("SWARP");
    only_for(uses_solver);
    t.number(
         "synthetic_weight", [](P& p) -> double& { return p.options.warp.synthetic_weight; }, 0.0, 1.0, "weight",
         "weight of synthesized samples in the SWARP re-projection term")
        .group("SWARP");
    only_for(uses_solver);
  }
  if (applies(is_selective)) {
    t.flag(
        "use_probability", [](P& p) -> bool& { return p.options.use_probability; },
        "scale each superpixel's blend weight by its label probability (Eq. 3.18)");
    only_for(is_selective);
  }
  if (applies(is_ulr)) {
    t.choice(
        "proxy", [](P& p) -> Proxy& { return p.options.proxy; },
        {{"mesh", Proxy::Mesh}, {"superpixels", Proxy::Superpixels}},
        "ULR geometry: the scene mesh (superpixels when the scene has none) or the "
        "chosen views' fronto-parallel superpixels");
    only_for(is_ulr);
  }
  if (!method) return t;
  t.number("timing_frames", &P::timing_frames, 0, 100000, "frames",
           "measured renders per camera for the median/p95 frame time; 0 renders each once")
      .group("timing")
      .number("warmup", &P::warmup, 0, 1000, "frames", "unmeasured renders per camera before timing")
      .group("timing")
      .flag("sync_frames", &P::sync_frames,
            "wait for the GL after every timed render (glFinish): frame_ms is each render's latency; off, "
            "a camera's timed renders queue back to back as a viewer's frames do and frame_ms is their "
            "throughput (wall time to the last one's completion per render)")
      .group("timing");
  return t;
}

}  // namespace

std::string type_id(RenderMethod m) {
  std::string s(to_string(m));
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return "ibr.render." + s;
}

std::optional<RenderMethod> method_of_type(std::string_view type) {
  for (RenderMethod m : kRenderMethods)
    if (type == type_id(m)) return m;
  return std::nullopt;
}

const ParamTable<NodeParams>& node_param_table(RenderMethod m) {
  static const std::array<ParamTable<NodeParams>, kRenderMethods.size()> tables = {
      make_table(kRenderMethods[0]), make_table(kRenderMethods[1]), make_table(kRenderMethods[2]),
      make_table(kRenderMethods[3]), make_table(kRenderMethods[4])};
  return tables[static_cast<std::size_t>(m)];
}

const ParamTable<NodeParams>& path_param_table() {
  static const ParamTable<NodeParams> table = make_table(std::nullopt);
  return table;
}

NodeParams node_params(RenderMethod m, const json& params) {
  NodeParams p = node_param_table(m).read(params);
  check_options(p.options);
  return p;
}

}  // namespace ibrflow::render_ibr
