// Seconds to label every superpixel of 6 views of a textured slanted plane
// (320 x 240, each scored in its 4 neighbours), by superpixel count; prepare
// (SWARP systems, reference depth, pixel lists) and scoring separately.
#include "plane_scene.h"

#include <benchmark/benchmark.h>

using namespace ibrflow::select_bayes;
using namespace ibrflow::select_bayes::test;

namespace {

std::vector<ViewInput> scene(int count) {
  Layout l;
  l.width = 320, l.height = 240, l.f = 260;
  const int cell = std::max(2, static_cast<int>(std::sqrt(320.0 * 240.0 / count)));
  l.cell_w = l.cell_h = cell;
  l.width = 320 / cell * cell, l.height = 240 / cell * cell;
  return make_views({0.0, 0.1, 0.2, 0.3, 0.4, 0.5}, slanted(30), l);
}

void BM_Prepare(benchmark::State& st) {
  const auto in = scene(static_cast<int>(st.range(0)));
  const BayesParams p;
  for (auto _ : st) benchmark::DoNotOptimize(prepare(in, p));
  st.counters["superpixels"] = static_cast<double>(in[0].segmentation.superpixels.size() * in.size());
}

void BM_Label(benchmark::State& st) {
  const auto in = scene(static_cast<int>(st.range(0)));
  BayesParams p;
  p.pixel_stride = static_cast<int>(st.range(1));
  const auto views = prepare(in, p);
  for (auto _ : st) benchmark::DoNotOptimize(label_views(views, p));
  st.counters["superpixels"] = static_cast<double>(in[0].segmentation.superpixels.size() * in.size());
}

}  // namespace

BENCHMARK(BM_Prepare)->Arg(300)->Arg(1200)->Arg(4800)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Label)
    ->Args({300, 1})
    ->Args({1200, 1})
    ->Args({1200, 2})
    ->Args({4800, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_MAIN();
