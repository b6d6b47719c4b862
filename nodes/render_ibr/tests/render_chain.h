// The preprocessing chain of the render node tests on a tiny synthetic
// street (10 views of 128 x 96, views 2 and 7 held out): ibr.scene.synthetic
// -> slic -> depth samples -> synthesis -> planes, and the links of a render
// node to it.
#pragma once

#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/render_ibr/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"

#include "ibrflow_test/runtime.h"

#include <string>

namespace ibrflow::test {

inline void register_render_chain(Registry& r) {
  register_scene_synthetic_nodes(r);
  register_segment_slic_nodes(r);
  register_depth_samples_nodes(r);
  register_depth_synthesis_nodes(r);
  register_planes_nodes(r);
  register_render_ibr_nodes(r);
}

inline Graph render_chain(const fs::path& base_dir) {
  Graph g;
  g.id = "test";
  g.base_dir = base_dir;
  g.nodes = {
      node("scene", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 128}, {"height", 96}}),
      node("slic", "ibr.segment.slic", {{"count", 80}}), node("samples", "ibr.depth.samples", {{"use_mesh", false}}),
      node("syn", "ibr.depth.synthesis"), node("planes", "ibr.geometry.planes")};
  for (const char* l :
       {"scene.scene -> slic.scene", "scene.scene -> samples.scene", "slic.superpixels -> samples.superpixels",
        "scene.scene -> syn.scene", "slic.superpixels -> syn.superpixels", "samples.depth_samples -> syn.depth_samples",
        "scene.scene -> planes.scene", "slic.superpixels -> planes.superpixels",
        "syn.depth_samples -> planes.depth_samples"})
    g.links.push_back(link(l));
  return g;
}

// A render node `id` of `type` fed by the chain; `cameras` (a scene output of
// node "scene", or empty for ibr.render.path) goes to its cameras input.
inline void add_renderer(Graph& g, const std::string& id, const std::string& type, json params,
                         const std::string& cameras) {
  g.nodes.push_back(node(id, type, std::move(params)));
  for (const std::string& l : {"scene.scene -> " + id + ".scene", "slic.superpixels -> " + id + ".superpixels",
                               "syn.depth_samples -> " + id + ".depth_samples", "planes.planes -> " + id + ".planes"})
    g.links.push_back(link(l));
  if (!cameras.empty()) g.links.push_back(link("scene." + cameras + " -> " + id + ".cameras"));
}

}  // namespace ibrflow::test
