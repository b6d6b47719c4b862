// Morphing an aligned CAD model onto the photos (thesis §4.6.2): its
// semi-convex hull, posed, is rasterised in every view; each silhouette
// point matched to an image edge (the alignment's matching, §4.5.2) moves
// its nearest hull vertex by the image displacement back-projected at that
// vertex's depth, i.e. onto the matched pixel's line of view; the rest of
// the hull follows as rigidly as possible (ARAP, Sorkine & Alexa 2007).
// Matches from several views average per vertex, so each view moves the
// vertex across its own line of sight only.
#pragma once

#include "ibrflow/mesh_morph/arap.h"
#include "ibrflow/pose_align/align.h"

#include <functional>
#include <string>
#include <vector>

namespace ibrflow::mesh_morph {

struct MorphOptions {
  int rounds = 2;         // match <-> deform alternations
  double scale = 0.5;     // silhouettes and edges at this fraction of the views' size
  int contour_step = 2;   // px (scaled) between silhouette points
  double search_px = 12;  // edge search along the normal, each side, px of the views
  double angle_deg = 15;  // edge gradient vs silhouette normal
  double canny_low = 30, canny_high = 90;
  double max_move = 0.1;  // a target farther than this fraction of the car length is dropped
  double stiffness = 10;  // of a matched vertex's target against the mesh's rigidity
  int arap_iterations = 10;
};

struct MorphResult {
  bool ok = false;                               // false: the mesh is the posed hull, unmoved; `note` says why
  data::TriMesh mesh;                            // world coordinates
  int rounds = 0, matches = 0, constrained = 0;  // last round's matches and vertices they move
  double mean_move = 0, max_move = 0;            // of the vertices from the posed hull, scene units
  std::string note;
};

// `hull` in the database's model frame, `length` the car's length in the
// scene (model length times the pose's scale).
MorphResult morph_object(const data::TriMesh& hull, const Eigen::Matrix4d& model_to_world, double length,
                         const std::vector<const pose_align::ViewImage*>& views, const MorphOptions& o,
                         const std::function<void()>& check_cancel = {});

// The alignment's matching options for these morph options.
pose_align::AlignOptions matching(const MorphOptions& o);

}  // namespace ibrflow::mesh_morph
