// The object-chain evaluation node:
//   ibr.eval.objects  truth, detections [, poses, database, scene] -> metrics
//                     detection AP / precision / recall, retrieval top-1 / top-5
//                     (or dimension error when the true model is held out of
//                     the database), rotation / translation / scale error,
//                     posed-box IoU, the chain's seconds, per-car crops
#pragma once

#include "ibrflow/eval_objects/score.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_eval_objects_nodes(Registry& registry);

namespace eval_objects {
// Each param bound once to its EvalObjectsOptions field.
const ParamTable<EvalObjectsOptions>& objects_params();
NodeType objects_node();
}  // namespace eval_objects

}  // namespace ibrflow
