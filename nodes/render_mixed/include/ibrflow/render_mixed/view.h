// The interactive view of ibr.render.mixed (ibrflow/view.h): the node's
// passes with its params, in modes Mixed (the cars over the background, as
// the node renders), Background (the selective background without the
// cars' superpixels), Cars (the cars by ULR alone) and Selective (no
// substitution), with the hole-filling switch.
#pragma once

#include "ibrflow/view.h"

#include <memory>

namespace ibrflow::render_mixed {

// Reads the sources and the cars (no GL call); the renderers are built on
// the first frame that needs them. Throws std::runtime_error naming a
// missing input or a bad param.
std::unique_ptr<NodeView> make_mixed_view(const ViewRequest& request);

}  // namespace ibrflow::render_mixed
