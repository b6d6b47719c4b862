// A pretrained detector through OpenCV DNN:
//   ibr.detect.dnn   scene (+ model) -> detections
// The ports of every detector (ibr.detect.cars): scene and an optional
// trained model in, detections out; a linked model of kind "dnn" names the
// network instead of the params.
#pragma once

#include "ibrflow/detect_dnn/dnn.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_detect_dnn_nodes(Registry& registry);

namespace detect_dnn {
const ParamTable<DnnOptions>& param_table();
}  // namespace detect_dnn

}  // namespace ibrflow
