// Morphing the aligned CAD models onto the photos' silhouettes:
//   ibr.mesh.morph  poses (aligned) + detections + scene + database -> poses
//                   (each posed object's morphed hull, world frame, in
//                   morphed/object_NNN.ply, named by extra.morph.mesh)
#pragma once

#include "ibrflow/data/objects.h"
#include "ibrflow/mesh_morph/morph.h"
#include "ibrflow/mesh_semiconvex/hull.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <map>

namespace ibrflow {

void register_mesh_morph_nodes(Registry& registry);

namespace mesh_morph {

struct MorphNodeOptions {
  MorphOptions morph;
  mesh_semiconvex::SemiconvexOptions hull = [] {
    mesh_semiconvex::SemiconvexOptions h;
    h.final_faces = 2000;  // enough vertices on a car's outline for the silhouettes to pull
    return h;
  }();
};
const ParamTable<MorphNodeOptions>& param_table();

// The file of object `id`'s morphed mesh in the node's output.
std::string morphed_file(int id);

// The morphed meshes (world frame) that `poses`, read from this node's
// output `a`, name in extra.morph.mesh, by object; objects whose morph did
// not succeed are absent. NodeError naming input `port` for a missing or
// unreadable file.
std::map<int, data::TriMesh> read_morphed(const Artifact& a, const data::ObjectPoses& poses, const char* port);

}  // namespace mesh_morph

}  // namespace ibrflow
