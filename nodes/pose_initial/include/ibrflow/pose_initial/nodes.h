// Initial CAD model pose:
//   ibr.pose.initial  poses (retrieved) + detections + scene + database -> poses (posed)
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/pose_initial/pose.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_pose_initial_nodes(Registry& registry);

namespace pose_initial {
const ParamTable<PoseOptions>& param_table();
// At most `n` vertices of `v`: the extremes along each axis, then evenly spaced ones.
std::vector<Eigen::Vector3d> subsample(const std::vector<Eigen::Vector3d>& v, int n);
}  // namespace pose_initial

}  // namespace ibrflow
