// The stereo's cost per view on a textured slanted plane seen by a
// reference and four sources along a street-like baseline: the photometric
// pass (default sweeps) and the geometric pass (default sweeps, the
// sources' exact depth maps as theirs). The argument is the view width;
// 512 is a 1024-px photo at the default scale 0.5.
#include "plane_views.h"

#include <benchmark/benchmark.h>

namespace {

using namespace ibrflow;

struct Rig {
  mvs::StereoView ref;
  std::vector<mvs::StereoView> sources;
  std::vector<mvs::DepthNormal> truth;
};

data::Camera camera(int width, const Eigen::Vector3d& centre, double yaw_deg) {
  data::Camera c = test::camera_at(centre, "v", yaw_deg);
  const double s = static_cast<double>(width) / test::kW;
  c.width = width;
  c.height = static_cast<int>(test::kH * s);
  c.fx *= s, c.fy *= s, c.cx *= s, c.cy *= s;
  return c;
}

Rig rig(int width) {
  test::Plane plane;
  plane.p0 = {0, 0, 6};
  plane.n = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1);
  Rig r;
  r.ref = plane.render(camera(width, {0, 0, 0}, 0));
  for (double x : {-0.6, -0.3, 0.3, 0.6}) {
    cv::Mat depth;
    r.sources.push_back(plane.render(camera(width, {x, 0.05 * x, 0}, 2 * x), &depth));
    mvs::DepthNormal m;
    m.depth = depth;
    m.normal = cv::Mat(depth.size(), CV_32FC3, cv::Scalar(0, 0, -1));
    m.cost = cv::Mat(depth.size(), CV_32F, cv::Scalar(0));
    r.truth.push_back(m);
  }
  return r;
}

void BM_Photometric(benchmark::State& state) {
  const Rig r = rig(static_cast<int>(state.range(0)));
  const mvs::PatchMatchOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(mvs::patchmatch(r.ref, r.sources, 2.0, 20.0, o));
  state.counters["px"] = r.ref.grey.total();
}

void BM_Geometric(benchmark::State& state) {
  const Rig r = rig(static_cast<int>(state.range(0)));
  mvs::PatchMatchOptions o;
  const mvs::DepthNormal first = mvs::patchmatch(r.ref, r.sources, 2.0, 20.0, o);
  o.iterations = 2;  // the node's default geometric_iterations
  std::vector<const mvs::DepthNormal*> theirs;
  for (const auto& m : r.truth) theirs.push_back(&m);
  for (auto _ : state) benchmark::DoNotOptimize(mvs::patchmatch(r.ref, r.sources, 2.0, 20.0, o, &first, theirs));
  state.counters["px"] = r.ref.grey.total();
}

}  // namespace

BENCHMARK(BM_Photometric)->Arg(64)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Geometric)->Arg(64)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
