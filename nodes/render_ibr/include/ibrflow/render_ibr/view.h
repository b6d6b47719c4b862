// The interactive view of the ibr.render.* nodes, ibr.render.path included
// (ibrflow/view.h): the node's own renderer with its params, in any mode (FPLAN, PLAN, SWARP,
// Selective when labels are linked, ULR), with switches for the SWARP solver,
// hole filling and the label overlay (thesis Fig. 3.9).
#pragma once

#include "ibrflow/view.h"

#include <memory>

namespace ibrflow::render_ibr {

// A ViewFactory: reads the sources (no GL call); the renderer is built on the
// first frame. Throws std::runtime_error naming a missing input or bad param.
std::unique_ptr<NodeView> make_render_view(const ViewRequest& request);

}  // namespace ibrflow::render_ibr
