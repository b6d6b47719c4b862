// The small scene most tests share: generating it once per test binary keeps
// CI fast (rendering and MVS run on the CPU there).
#pragma once

#include "ibrflow/scene_synthetic/generate.h"

namespace ibrflow::scene_synthetic::fixture {

inline StreetSpec small_spec(std::uint32_t seed = 1) {
  StreetSpec s;
  s.seed = seed;
  s.width = 160;
  s.height = 120;
  return s;
}

inline MvsParams small_mvs(std::uint32_t seed = 1) {
  MvsParams m;
  m.seed = seed;
  m.sample_density = 0.05;  // enough candidates per material at 160x120
  return m;
}

inline const Generated& small_scene() {
  static const Generated g = generate(small_spec(), small_mvs(), true);
  return g;
}

}  // namespace ibrflow::scene_synthetic::fixture
