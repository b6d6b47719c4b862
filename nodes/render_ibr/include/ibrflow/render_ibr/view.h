// The interactive view of the ibr.render.* nodes, ibr.render.path included
// (ibrflow/view.h): the node's own renderer with its params, in any mode (FPLAN, PLAN, SWARP,
// Selective when labels are linked, ULR), with switches for the SWARP solver,
// hole filling and the label overlay (thesis Fig. 3.9).
#pragma once

#include "ibrflow/render_ibr/node_params.h"
#include "ibrflow/view.h"

#include <memory>

namespace ibrflow::render_ibr {

// What a render node's ViewFactory calls with the node's method and the table
// its params are declared by: reads the sources (no GL call); the renderer is
// built on the first frame. Throws std::runtime_error naming a missing input
// or a bad param.
// Throws std::runtime_error when the current context is older than OpenGL
// 4.5 core, which the renderers need: for views built on a host's context.
void require_gl45();

std::unique_ptr<NodeView> make_render_view(const ViewRequest& request, RenderMethod method,
                                           const ParamTable<NodeParams>& params);

}  // namespace ibrflow::render_ibr
