// Per-target-camera cost of SWARP (Google Benchmark): one iteration solves
// every superpixel of one source view (2000 superpixels of 20 samples on
// random planes, grid 4: 32 unknowns each) for one target camera. The
// per_frame / prefactored ratio is what factoring once per source view
// saves (the SWARP system matrix does not depend on the target camera);
// threads: 1 = a plain loop, 0 = TBB on all cores.
// Also: preparing the systems of a view, and the planar patches of a view.
#include "ibrflow/warp/superpixel_warp.h"

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <random>

using namespace ibrflow;
using namespace ibrflow::warp;

namespace {

constexpr int kColumns = 50, kRows = 40;  // 2000 superpixels
constexpr int kSamples = 20;
constexpr int kCell = 20;  // px

data::Camera camera(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  data::Camera c;
  c.width = kColumns * kCell;
  c.height = kRows * kCell;
  c.fx = c.fy = 900;
  c.cx = c.width / 2.0;
  c.cy = c.height / 2.0;
  c.R = R;
  c.t = t;
  return c;
}

SourceView make_view() {
  SourceView v;
  v.camera = camera(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0, 1), tilt(-0.5, 0.5);
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kColumns; ++c) {
      SuperpixelGeometry g;
      g.bbox = cv::Rect(c * kCell, r * kCell, kCell, kCell);
      const Eigen::Vector3d n = Eigen::Vector3d(tilt(rng), tilt(rng), -1).normalized();
      const double depth = 3 + 3 * u01(rng);
      const Eigen::Vector3d centre((g.bbox.x + kCell / 2.0 - v.camera.cx) / v.camera.fx,
                                   (g.bbox.y + kCell / 2.0 - v.camera.cy) / v.camera.fy, 1);
      g.plane.n = n;
      g.plane.d = -n.dot(depth * centre);
      g.plane.median_depth = depth;
      g.plane.flags = data::kPlaneValid | data::kFrontoValid;
      for (int k = 0; k < kSamples; ++k) {
        data::DepthSample s;
        s.superpixel = static_cast<int>(v.superpixels.size());
        s.xy = {g.bbox.x + kCell * u01(rng), g.bbox.y + kCell * u01(rng)};
        const Eigen::Vector3d ray((s.xy.x() - v.camera.cx) / v.camera.fx, (s.xy.y() - v.camera.cy) / v.camera.fy, 1);
        s.depth = -g.plane.d / n.dot(ray) * (1 + 0.01 * tilt(rng));
        if (k % 4 == 3) s.flags = data::kSampleSynthetic;
        g.samples.push_back(s);
      }
      g.real_samples = kSamples - kSamples / 4;
      v.superpixels.push_back(std::move(g));
    }
  return v;
}

const SourceView& view() {
  static const SourceView v = make_view();
  return v;
}

const data::Camera& target() {
  static const data::Camera t =
      camera(Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix(),
             Eigen::Vector3d(-0.3, 0.05, 0.1));
  return t;
}

const std::vector<SwarpSystem>& systems(Solver s) {
  static const std::vector<SwarpSystem> per_frame = prepare_swarp(view(), {}, Solver::PerFrame);
  static const std::vector<SwarpSystem> prefactored = prepare_swarp(view(), {}, Solver::Prefactored);
  return s == Solver::PerFrame ? per_frame : prefactored;
}

// Returns how many solved, so the work cannot be optimised away.
int solve_range(const std::vector<SwarpSystem>& sys, std::size_t begin, std::size_t end) {
  std::vector<Eigen::Vector2d> warped;
  double depth = 0;
  int ok = 0;
  for (std::size_t i = begin; i < end; ++i) ok += sys[i].solve(view().camera, target(), warped, depth);
  benchmark::DoNotOptimize(warped.data());
  return ok;
}

void BM_SolveView(benchmark::State& state) {
  const Solver solver = state.range(0) == 0 ? Solver::PerFrame : Solver::Prefactored;
  const bool parallel = state.range(1) == 0;
  const auto& sys = systems(solver);
  int ok = 0;
  for (auto _ : state) {
    if (!parallel) {
      ok = solve_range(sys, 0, sys.size());
    } else {
      std::atomic<int> count{0};
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(0, sys.size(), 16),
          [&](const tbb::blocked_range<std::size_t>& r) { count += solve_range(sys, r.begin(), r.end()); });
      ok = count;
    }
  }
  if (ok != static_cast<int>(sys.size())) state.SkipWithError("a superpixel did not solve");
  state.SetLabel(std::string(to_string(solver)) + (parallel ? " tbb" : " 1 thread"));
  state.counters["superpixels"] = static_cast<double>(sys.size());
}
BENCHMARK(BM_SolveView)
    ->ArgNames({"prefactored", "serial"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_PrepareView(benchmark::State& state) {
  const Solver solver = state.range(0) == 0 ? Solver::PerFrame : Solver::Prefactored;
  for (auto _ : state) benchmark::DoNotOptimize(prepare_swarp(view(), {}, solver).data());
  state.SetLabel(std::string(to_string(solver)) + " tbb");
}
BENCHMARK(BM_PrepareView)->ArgName("prefactored")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PlanarPatches(benchmark::State& state) {
  const Method method = static_cast<Method>(state.range(0));
  for (auto _ : state)
    for (int i = 0; i < static_cast<int>(view().superpixels.size()); ++i)
      benchmark::DoNotOptimize(map_superpixel(view(), i, method, target(), nullptr).patch());
  state.SetLabel(std::string(to_string(method)) + " 1 thread");
}
BENCHMARK(BM_PlanarPatches)->ArgName("method")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
