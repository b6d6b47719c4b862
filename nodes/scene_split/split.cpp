#include "ibrflow/scene_split/split.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ibrflow::scene_split {

Split split_scene(const data::Scene& scene, const SplitOptions& o) {
  if (o.every < 2) throw std::invalid_argument("'every' is " + std::to_string(o.every) + "; it must be >= 2");
  if (o.offset < 0 || o.offset >= o.every)
    throw std::invalid_argument("'offset' is " + std::to_string(o.offset) + "; it must be in [0, " +
                                std::to_string(o.every - 1) + "]");
  if (o.min_track < 1) throw std::invalid_argument("'min_track' must be >= 1");
  const int n = static_cast<int>(scene.cameras.size());
  if (n < 2) throw std::invalid_argument("the scene has " + std::to_string(n) + " view(s); a split needs at least 2");
  std::vector<bool> held(static_cast<std::size_t>(n), false);
  int count = 0;
  for (int i = 0; i < n; ++i)
    if (i % o.every == o.offset) {
      held[static_cast<std::size_t>(i)] = true;
      ++count;
    }
  if (count == 0) held[static_cast<std::size_t>(std::min(o.offset, n - 1))] = true;

  Split s;
  s.training.format = s.heldout.format = scene.format;
  s.training.source = s.heldout.source = scene.source;
  s.training.to_internal = s.heldout.to_internal = scene.to_internal;
  s.training.extra = s.heldout.extra = scene.extra;
  s.training.mesh = scene.mesh;
  std::vector<int> new_index(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    const auto& c = scene.cameras[static_cast<std::size_t>(i)];
    if (held[static_cast<std::size_t>(i)]) {
      s.heldout.cameras.push_back(c);
      s.heldout_index.push_back(i);
    } else {
      new_index[static_cast<std::size_t>(i)] = static_cast<int>(s.training.cameras.size());
      s.training.cameras.push_back(c);
      s.training_index.push_back(i);
    }
  }
  if (s.training.cameras.empty()) throw std::invalid_argument("no view is left to train on");
  for (const auto& p : scene.points) {
    data::ScenePoint q = p;
    q.track.clear();
    for (const auto& ob : p.track) {
      if (ob.view < 0 || ob.view >= n) continue;
      const int v = new_index[static_cast<std::size_t>(ob.view)];
      if (v >= 0) q.track.push_back({v, ob.xy});
    }
    if (static_cast<int>(q.track.size()) >= o.min_track) s.training.points.push_back(std::move(q));
  }
  s.training.extra["split"] = {
      {"every", o.every}, {"offset", o.offset}, {"role", "training"}, {"views", s.training_index}};
  s.heldout.extra["split"] = {
      {"every", o.every}, {"offset", o.offset}, {"role", "heldout"}, {"views", s.heldout_index}};
  return s;
}

}  // namespace ibrflow::scene_split
