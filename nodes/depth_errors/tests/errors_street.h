// The synthetic street through the selective preprocessing, DAISY, the
// depth-error labels and their scores, as a graph for the tests of the
// depth plugin's families (errors here, correction in nodes/depth_correct).
#pragma once

#include "ibrflow/depth_errors/evaluate.h"
#include "ibrflow/depth_errors/nodes.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/feature_daisy/nodes.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow_test/runtime.h"

namespace ibrflow::test {

struct ErrorsStreet {
  Runtime rt;
  ErrorsStreet() {
    register_scene_synthetic_nodes(rt.registry());
    register_segment_slic_nodes(rt.registry());
    register_depth_samples_nodes(rt.registry());
    register_depth_synthesis_nodes(rt.registry());
    register_planes_nodes(rt.registry());
    feature_daisy::register_feature_daisy_nodes(rt.registry());
    depth_errors::register_depth_errors_nodes(rt.registry());
    depth_errors::register_depth_errors_eval_node(rt.registry());
  }
  // 10 views at 320 x 240 (8 training), DAISY at full size with radius 7
  // (the default 15 at 512 px, scaled), labels at 160 x 120.
  Graph graph() {
    Graph g;
    g.id = "errors";
    g.base_dir = rt.dir();
    g.nodes = {
        node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}}),
        node("slic", "ibr.segment.slic", {{"count", 300}}),
        node("samples", "ibr.depth.samples", {{"use_mesh", false}}),
        node("synthesis", "ibr.depth.synthesis"),
        node("planes", "ibr.geometry.planes"),
        node("daisy", "ibr.feature.daisy", {{"scale", 1.0}, {"radius", 7.0}}),
        node("errors", "ibr.depth.errors"),
        node("score", "ibr.eval.depth_errors")};
    for (const char* l :
         {"street.scene -> slic.scene", "street.scene -> samples.scene", "slic.superpixels -> samples.superpixels",
          "street.scene -> synthesis.scene", "slic.superpixels -> synthesis.superpixels",
          "samples.depth_samples -> synthesis.depth_samples", "street.scene -> planes.scene",
          "slic.superpixels -> planes.superpixels", "synthesis.depth_samples -> planes.depth_samples",
          "street.scene -> daisy.scene", "street.scene -> errors.scene", "daisy.features -> errors.features",
          "slic.superpixels -> errors.superpixels", "planes.planes -> errors.planes", "errors.errors -> score.errors",
          "street.truth -> score.truth"})
      g.links.push_back(link(l));
    return g;
  }
};

}  // namespace ibrflow::test
