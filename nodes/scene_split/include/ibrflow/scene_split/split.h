// Leave-views-out split of a calibrated scene for novel-view benchmarks:
// every k-th view is held out (the common protocol of NeRF-style papers holds
// out i % 8 == 0), the rest trains. Points keep only their training
// observations, and a point needs `min_track` of them to stay, so the
// training scene holds no geometry that only the held-out views saw.
#pragma once

#include "ibrflow/data/scene.h"

#include <vector>

namespace ibrflow::scene_split {

struct SplitOptions {
  int every = 8;   // hold out view i when i % every == offset; >= 2
  int offset = 0;  // 0 <= offset < every
  int min_track = 2;
};

struct Split {
  data::Scene training, heldout;                   // heldout: cameras only, no points
  std::vector<int> training_index, heldout_index;  // original camera indices
};

// Throws std::invalid_argument naming the option or saying why no split
// exists (fewer than 2 views, no view held out or none left to train on).
// When no index i < views has i % every == offset, the view nearest to the
// offset is held out, so a short capture still gets one test view.
Split split_scene(const data::Scene& scene, const SplitOptions& o);

}  // namespace ibrflow::scene_split
