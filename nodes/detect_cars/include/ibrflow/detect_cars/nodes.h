// Car detection trained by ibrflow itself:
//   ibr.detect.train  database -> model        HOG + linear SVM per viewpoint component
//   ibr.detect.cars   scene (+ model) -> detections
// ibr.detect.cars has the ports of every detector (ibr.detect.dnn): scene
// and an optional trained model in, detections out.
#pragma once

#include "ibrflow/detect_cars/detector.h"
#include "ibrflow/detect_cars/train.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_detect_cars_nodes(Registry& registry);

namespace detect_cars {
const ParamTable<TrainOptions>& train_param_table();
const ParamTable<DetectOptions>& detect_param_table();
}  // namespace detect_cars

}  // namespace ibrflow
