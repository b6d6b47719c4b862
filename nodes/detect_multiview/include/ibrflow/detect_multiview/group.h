// Per-view boxes -> objects in 3D (thesis §4.4.1: a car is one object seen
// by several photos). Each box is lifted to a 3D centre by the depth of the
// scene points seen inside its central part (or, without points, by the
// size a car of `prior_height` would have at that distance); centres close
// relative to the object's own size join one object, never two boxes of one
// view; objects seen by at least `min_views` views are kept and projected
// into every other view, where a missed box is added and flagged inferred.
// Scale-free: distances are in units of the object's apparent size, so
// normalised scenes (COLMAP) and metric ones (synthetic) behave alike.
#pragma once

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <vector>

namespace ibrflow::detect_multiview {

struct GroupOptions {
  double merge = 0.6;         // centres closer than this times the object's width join
  int min_views = 2;          // views an object must be detected in
  double central = 0.5;       // share of the box (around its centre) whose points give the depth
  int min_points = 3;         // points needed for a depth; fewer: the size prior
  double prior_height = 1.5;  // car height in scene units for the size prior (metres: 1.5)
  bool infer_missing = true;  // add boxes where an object projects but was not detected
  double min_visible = 0.5;   // share of an inferred box that must lie in the image
};

struct Lifted {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double width = 0, height = 0;  // of the box at that depth, scene units
  double depth = 0;
  bool from_points = false;
};

// The 3D centre of a box in `cam`, from the points of `scene` observed in
// view `view` (their tracks) inside the central part of the box.
Lifted lift_box(const data::Scene& scene, int view, const data::Box& box, const GroupOptions& o);

// Groups the boxes of `in` (views matched to `scene` cameras by name) into
// objects; returns the boxes with their `object` ids, inferred boxes and the
// objects list. Views of `in` missing from the scene are kept ungrouped.
data::Detections group_detections(const data::Detections& in, const data::Scene& scene, const GroupOptions& o);

}  // namespace ibrflow::detect_multiview
