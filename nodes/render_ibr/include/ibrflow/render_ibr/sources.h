// The renderer's source views read from the preprocessing artifacts, matched
// by camera name: for the nodes, the benchmark and a viewer.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/render_ibr/renderer.h"

#include <functional>
#include <vector>

namespace ibrflow::render_ibr {

struct SourceArtifacts {
  const Artifact* scene = nullptr;  // training scene (cameras, images)
  const Artifact* superpixels = nullptr;
  const Artifact* depth_samples = nullptr;
  const Artifact* planes = nullptr;
  const Artifact* labels = nullptr;  // optional
};

// One SourceInput per superpixel view, in that artifact's order, read in
// parallel (TBB); `on_view` (optional) is called per view read, from any
// thread, e.g. to check for cancellation. Throws std::invalid_argument naming
// the view and the input ('scene', 'depth_samples', 'planes', 'labels') that
// lacks it or disagrees.
std::vector<SourceInput> read_sources(const SourceArtifacts& in, const std::function<void()>& on_view = {});

}  // namespace ibrflow::render_ibr
