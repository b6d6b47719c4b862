// What the mixed renderer's node and its view read and prepare alike: the
// posed cars from the chain's artifacts, and the background's sources
// without the cars' superpixels.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_mixed/nodes.h"

#include <functional>
#include <vector>

namespace ibrflow::render_mixed {

// The cars of an ObjectPoses artifact (ibr.mesh.morph's, whose files hold
// the morphed meshes, or ibr.pose.align's) as world meshes of `which`;
// `database` (may be null) gives the stock models. Throws NodeError naming
// the input ('poses', 'database') that is missing or bad.
std::vector<PosedCar> read_cars(const Artifact& poses, const Artifact* database, CarMesh which);

// Labels none, in every source, the superpixels the cars cover (car_cover,
// car_margin_px of `p`); per view name, how many it dropped. `on_view` runs
// before each view (a cancellation check).
json drop_cars(std::vector<render_ibr::SourceInput>& sources, const std::vector<PosedCar>& cars, const MixedParams& p,
               const std::function<void()>& on_view = {});

// The car pass's options: the background's, with the cars' view count, the
// mesh proxy and no hole filling (the car covers only where it is seen).
render_ibr::RenderOptions car_options(const MixedParams& p);

}  // namespace ibrflow::render_mixed
