// ibr.depth.learn and ibr.depth.refine (thesis 5.3): the learned depth
// correction, trained on synthetic truth and applied to any view.
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow::depth_learn {

struct LearnParams {
  int channels = 32;
  int steps = 8000;
  int batch = 16;
  int crop = 48;
  double learning_rate = 2e-3;
  int seed = 1;
  int validation_every = 5;  // every k-th view of each input set is kept out of training
};

struct RefineParams {
  bool only_flagged = false;  // apply the prediction only where the labels flag an error
  double min_change = 0.05;   // |log ratio| below this is left at 0: small predictions are noise
};

const ParamTable<LearnParams>& learn_param_table();
const ParamTable<RefineParams>& refine_param_table();
void register_depth_learn_nodes(Registry& registry);

}  // namespace ibrflow::depth_learn
