// Frame time per method (Google Benchmark) on the synthetic street at
// 320 x 240: ibr.scene.synthetic (16 views, every 8th held out) -> SLIC
// (~1200 superpixels) -> depth samples -> synthesis -> planes, run once
// through the executor into a temp cache; then each iteration renders one
// held-out camera (cycling) and reports the renderer's own frame time (CPU
// patches and solves + upload + draw + glFinish, readback excluded) as the
// manual time, with cpu_ms / gpu_ms as counters.
//
// Selective labels: all_swarp, planar (PLAN where the plane is valid, else
// FPLAN) and mix24 (every superpixel SWARP with probability 0.24 by a hash
// of its id, the thesis' Table 3.1 mean share, else planar).
#include "ibrflow/cache.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/render_ibr/renderer.h"
#include "ibrflow/render_ibr/sources.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

using namespace ibrflow;
using render_ibr::RenderMethod;

namespace {

namespace fs = std::filesystem;

struct Street {
  fs::path dir;
  std::vector<render_ibr::SourceInput> sources;
  std::vector<data::Camera> cameras;
  ~Street() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

GraphNode make_node(std::string id, std::string type, json params = json::object()) {
  GraphNode n;
  n.id = std::move(id);
  n.type = std::move(type);
  n.params = std::move(params);
  return n;
}

std::unique_ptr<Street> build_street() {
  auto s = std::make_unique<Street>();
  s->dir = fs::temp_directory_path() / unique_name("bench-render-ibr");
  Registry reg;
  register_scene_synthetic_nodes(reg);
  register_segment_slic_nodes(reg);
  register_depth_samples_nodes(reg);
  register_depth_synthesis_nodes(reg);
  register_planes_nodes(reg);
  Cache cache(s->dir / "cache");
  Graph g;
  g.id = "bench";
  g.base_dir = s->dir;
  g.nodes = {
      make_node("scene", "ibr.scene.synthetic", {{"views", 16}, {"heldout_every", 8}, {"width", 320}, {"height", 240}}),
      make_node("slic", "ibr.segment.slic", {{"count", 1200}}),
      make_node("samples", "ibr.depth.samples", {{"use_mesh", false}}), make_node("syn", "ibr.depth.synthesis"),
      make_node("planes", "ibr.geometry.planes")};
  for (const char* l :
       {"scene.scene -> slic.scene", "scene.scene -> samples.scene", "slic.superpixels -> samples.superpixels",
        "scene.scene -> syn.scene", "slic.superpixels -> syn.superpixels", "samples.depth_samples -> syn.depth_samples",
        "scene.scene -> planes.scene", "slic.superpixels -> planes.superpixels",
        "syn.depth_samples -> planes.depth_samples"})
    g.links.push_back(*parse_link(l));
  Executor ex(reg, cache);
  const RunResult r = ex.run(g, RunOptions{});
  if (!r.ok())
    for (const auto& n : r.nodes)
      if (!n.error.empty()) throw std::runtime_error(n.node + ": " + n.error);
  auto out = [&](const char* node, const char* port) { return Artifact::open(r.find(node)->outputs.at(port)); };
  const Artifact scene = out("scene", "scene"), sp = out("slic", "superpixels"), samples = out("syn", "depth_samples"),
                 planes = out("planes", "planes");
  s->sources = render_ibr::read_sources({&scene, &sp, &samples, &planes, nullptr});
  s->cameras = data::read_scene(out("scene", "heldout")).cameras;
  return s;
}

Street& street() {
  static std::unique_ptr<Street> s = build_street();
  return *s;
}

enum Labels { kNone = 0, kAllSwarp = 1, kPlanar = 2, kMix24 = 3 };

void set_labels(std::vector<render_ibr::SourceInput>& sources, Labels which) {
  for (auto& s : sources) {
    s.labels.assign(s.view.superpixels.size(), data::SuperpixelLabel{});
    for (std::size_t i = 0; i < s.labels.size(); ++i) {
      const auto& p = s.view.superpixels[i].plane;
      const int planar = (p.flags & data::kPlaneValid) ? 1 : (p.flags & data::kFrontoValid) ? 0 : -1;
      const bool swarp = which == kAllSwarp || (which == kMix24 && (i * 2654435761u) % 100 < 24);
      s.labels[i].label = planar < 0 ? -1 : swarp ? 2 : planar;
      s.labels[i].probability = 1;
    }
  }
}

// args: method, solver (0 per_frame, 1 prefactored), labels (Selective)
void BM_Frame(benchmark::State& state) {
  const auto method = static_cast<RenderMethod>(state.range(0));
  const auto solver = state.range(1) ? warp::Solver::Prefactored : warp::Solver::PerFrame;
  Street& st = street();
  auto sources = st.sources;
  if (method == RenderMethod::Selective) set_labels(sources, static_cast<Labels>(state.range(2)));
  gl::RenderThread& rt = gl::RenderThread::shared();
  std::unique_ptr<render_ibr::Renderer> r;
  rt.run([&] {
    r = std::make_unique<render_ibr::Renderer>(std::move(sources), render_ibr::RenderOptions{});
    if (render_ibr::uses_solver(method)) r->prepare(solver);
    for (const auto& c : st.cameras) r->render(c, method, solver);  // warm-up
  });
  std::size_t i = 0;
  double cpu = 0, gpu = 0, patches = 0;
  for (auto _ : state) {
    const auto fs = rt.run([&] { return r->render(st.cameras[i++ % st.cameras.size()], method, solver); });
    state.SetIterationTime(fs.frame_ms / 1000.0);
    cpu += fs.cpu_ms;
    gpu += fs.gpu_ms;
    patches += static_cast<double>(fs.patches);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["cpu_ms"] = cpu / n;
  state.counters["gpu_ms"] = gpu / n;
  state.counters["patches"] = patches / n;
  rt.run([&] { r.reset(); });
  state.SetLabel(std::string(render_ibr::to_string(method)) +
                 (render_ibr::uses_solver(method) ? std::string(" ") + std::string(warp::to_string(solver)) : "") +
                 (method == RenderMethod::Selective ? std::string(" ") + (state.range(2) == kAllSwarp ? "all_swarp"
                                                                          : state.range(2) == kPlanar ? "planar"
                                                                                                      : "mix24")
                                                    : ""));
}

void Args(benchmark::internal::Benchmark* b) {
  const auto F = static_cast<int>(RenderMethod::FPLAN), P = static_cast<int>(RenderMethod::PLAN),
             S = static_cast<int>(RenderMethod::SWARP), L = static_cast<int>(RenderMethod::Selective),
             U = static_cast<int>(RenderMethod::ULR);
  b->Args({F, 0, 0})->Args({P, 0, 0})->Args({S, 0, 0})->Args({S, 1, 0});
  for (int labels : {kAllSwarp, kPlanar, kMix24}) b->Args({L, 0, labels})->Args({L, 1, labels});
  b->Args({U, 0, 0});
  b->ArgNames({"method", "prefactored", "labels"})->UseManualTime()->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_Frame)->Apply(Args);

}  // namespace

BENCHMARK_MAIN();
