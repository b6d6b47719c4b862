// Rendering one synthetic view (GL only, and with readback) and the MVS
// simulation. On a machine without a GPU the GL figures are llvmpipe's.
// Wall time: the GL work runs on the render thread, not the timed one.
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/scene_synthetic/generate.h"

#include <benchmark/benchmark.h>

#include <map>

using namespace ibrflow::scene_synthetic;

namespace {

struct Setup {
  StreetSpec spec;
  SceneModel model;
  std::vector<PathView> path;
  std::unique_ptr<Renderer> renderer;
};

// One street per size, built once: generating textures is not what is timed.
Setup& setup(int width, int height) {
  static std::map<std::pair<int, int>, std::unique_ptr<Setup>> cache;
  auto& s = cache[{width, height}];
  if (!s) {
    s = std::make_unique<Setup>();
    s->spec.width = width;
    s->spec.height = height;
    s->model = build_street(s->spec);
    s->path = street_path(s->spec);
    s->renderer = std::make_unique<Renderer>(s->model);
  }
  return *s;
}

void draw(benchmark::State& state, int w, int h) {
  Setup& s = setup(w, h);
  std::size_t v = 0;
  for (auto _ : state) s.renderer->draw(s.path[v++ % s.path.size()].camera);  // ends with glFinish
  state.SetLabel(s.renderer->gl_info().gl_renderer + ", " + std::to_string(s.model.triangle_count()) + " triangles");
}

void render(benchmark::State& state, int w, int h) {
  Setup& s = setup(w, h);
  std::size_t v = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.renderer->render(s.path[v++ % s.path.size()].camera));
}

void mvs(benchmark::State& state, int w, int h) {
  Setup& s = setup(w, h);
  std::vector<ibrflow::data::Camera> cams;
  std::vector<ViewRender> renders;
  for (const auto& v : s.path)
    if (!v.heldout) {
      cams.push_back(v.camera);
      renders.push_back(s.renderer->render(v.camera));
    }
  const MvsParams p;
  MvsResult r;
  for (auto _ : state) r = simulate_mvs(cams, renders, p);
  state.SetLabel(std::to_string(cams.size()) + " views, " + std::to_string(r.points.size()) + " points");
  // Coverage at the node's defaults, for reports (see mvs.h for the definition).
  for (int m = 1; m < kMaterialCount; ++m)
    state.counters[std::string("cov_") + material_name(m)] = r.stats[static_cast<std::size_t>(m)].coverage();
}

}  // namespace

BENCHMARK_CAPTURE(draw, Small_160x120, 160, 120)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(draw, Default_512x384, 512, 384)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, Small_160x120, 160, 120)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render, Default_512x384, 512, 384)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(mvs, Small_160x120, 160, 120)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(mvs, Default_512x384, 512, 384)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
