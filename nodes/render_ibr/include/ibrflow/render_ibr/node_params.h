// The params of the ibr.render.* node types, declared once per method and
// read back into the renderer's options, for the nodes and for every view
// that renders "as the node would" (ibrflow view, the editor's panel).
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/render_ibr/renderer.h"

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace ibrflow::render_ibr {

struct NodeParams {
  RenderOptions options;
  warp::Solver solver = warp::Solver::PerFrame;  // SWARP and Selective
  int timing_frames = 30;                        // measured renders per camera
  int warmup = 3;                                // unmeasured renders per camera before timing
  bool sync_frames = false;                      // glFinish after every timed render (latency, not throughput)
};

inline constexpr std::array kRenderMethods = {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP,
                                              RenderMethod::Selective, RenderMethod::ULR};

// "ibr.render.fplan" ... "ibr.render.ulr".
std::string type_id(RenderMethod m);
// The method of a render node type id; nullopt for any other type.
std::optional<RenderMethod> method_of_type(std::string_view type);

// Every param of the method's node type, in declaration order.
const ParamTable<NodeParams>& node_param_table(RenderMethod m);
// ibr.render.path's render params: every method's (each named once, as in
// node_param_table), the method-specific ones enabled_if its `method` param
// names their method; no timing params (a path frame is rendered once).
// node_params(m, params) reads a method's options from its params.
const ParamTable<NodeParams>& path_param_table();
// A render node's resolved params as options; throws std::invalid_argument
// naming a bad value.
NodeParams node_params(RenderMethod m, const json& params);

}  // namespace ibrflow::render_ibr
