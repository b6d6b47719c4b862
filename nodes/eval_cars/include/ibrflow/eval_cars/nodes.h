// The evaluation of the aligned (later morphed, rendered) cars:
//   ibr.eval.cars  truth, detections, poses (aligned), database -> metrics cars.*
//   ibr.eval.true_poses  truth, database -> poses (the true cars: an oracle for ablations)
#pragma once

#include "ibrflow/eval_cars/score.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_eval_cars_nodes(Registry& registry);

namespace eval_cars {
const ParamTable<EvalCarsOptions>& param_table();
}  // namespace eval_cars

}  // namespace ibrflow
