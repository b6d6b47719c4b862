// The Bayesian labelling node:
//   ibr.select.bayes  scene, superpixels, depth_samples, planes [, truth] -> labels
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/select_bayes/bayes.h"

namespace ibrflow {

void register_select_bayes_nodes(Registry& registry);

namespace select_bayes {
// The node's params, each bound once to its BayesParams field.
const ParamTable<BayesParams>& param_table();
// The node's params as BayesParams; throws NodeError naming a bad value.
BayesParams params_from_json(const json& params);
}  // namespace select_bayes

}  // namespace ibrflow
