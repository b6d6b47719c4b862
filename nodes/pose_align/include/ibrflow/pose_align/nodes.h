// Multi-view alignment of the posed CAD models:
//   ibr.pose.align  poses (posed) + detections + scene + database -> poses (aligned)
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/pose_align/align.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_pose_align_nodes(Registry& registry);

namespace pose_align {
const ParamTable<AlignOptions>& param_table();

// Aligns every posed object of `poses` in the views where it has a box
// (detected or inferred); `image(i)` reads scene camera i's image (BGR),
// only for the views an object is aligned in; `meshes` and `lengths` per
// database model (empty meshes for models no object uses).
data::ObjectPoses align_objects(const data::ObjectPoses& poses, const data::Detections& det, const data::Scene& scene,
                                const std::function<cv::Mat(int camera)>& image,
                                const std::vector<data::TriMesh>& meshes, const std::vector<double>& lengths,
                                const AlignOptions& o,
                                const std::function<void(double, const std::string&)>& progress = {});
}  // namespace pose_align

}  // namespace ibrflow
