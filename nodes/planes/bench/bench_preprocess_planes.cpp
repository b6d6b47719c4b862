// Preprocessing speed of depth synthesis and plane fitting (Google
// Benchmark): one iteration processes one synthetic 1-Mpixel view (1000 x
// 1000) cut into a grid of ~1500 (or ~5000) superpixels, so the time per
// iteration is the figure "seconds per 1-Mpixel view" (goal: the
// whole preprocessing <= 30 s per view on 2 cores).
//
// The view: colour drifts across the image with blocks of another hue (Lab
// histograms of 3 x 20 bins); 70 % of the superpixels carry 20 noisy samples
// of a random plane, the rest none, so synthesis has ~30 % targets.
#include "ibrflow/depth_synthesis/synthesis.h"
#include "ibrflow/planes/plane_fit.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <random>

using namespace ibrflow;

namespace {

constexpr int kSize = 1000;
constexpr int kBins = 20;

std::vector<float> bump(double centre) {
  std::vector<float> h(3 * kBins);
  for (int c = 0; c < 3; ++c) {
    double sum = 0;
    for (int k = 0; k < kBins; ++k) sum += std::exp(-0.5 * std::pow((k - centre - c) / 1.5, 2));
    for (int k = 0; k < kBins; ++k)
      h[static_cast<std::size_t>(c * kBins + k)] =
          static_cast<float>(std::exp(-0.5 * std::pow((k - centre - c) / 1.5, 2)) / sum);
  }
  return h;
}

struct Case {
  data::SuperpixelView view;
  data::DepthSampleView real;       // input of synthesis
  data::DepthSampleView synthetic;  // its output, input of planes
  data::Camera cam;
};

Case make_case(int count) {
  Case c;
  const int g = std::max(1, static_cast<int>(std::lround(std::sqrt(count))));
  auto& v = c.view;
  v.name = "0000";
  v.labels = cv::Mat(kSize, kSize, CV_32S);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) v.labels.at<int>(y, x) = (y * g / kSize) * g + x * g / kSize;
  c.cam.width = c.cam.height = kSize;
  c.cam.fx = c.cam.fy = 900;
  c.cam.cx = c.cam.cy = kSize / 2.0;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.002);
  c.real.name = v.name;
  for (int j = 0; j < g; ++j)
    for (int i = 0; i < g; ++i) {
      data::Superpixel s;
      s.id = j * g + i;
      const int x0 = (i * kSize + g - 1) / g, x1 = ((i + 1) * kSize + g - 1) / g;
      const int y0 = (j * kSize + g - 1) / g, y1 = ((j + 1) * kSize + g - 1) / g;
      s.bbox = cv::Rect(x0, y0, x1 - x0, y1 - y0);
      s.pixels = s.bbox.area();
      s.centroid = {(x0 + x1) / 2.0, (y0 + y1) / 2.0};
      s.hist = bump(10.0 * i / g + 5.0 * ((i / 6 + j / 5) % 2) + u(rng));
      if (i > 0) s.neighbours.push_back(s.id - 1);
      if (i + 1 < g) s.neighbours.push_back(s.id + 1);
      if (j > 0) s.neighbours.push_back(s.id - g);
      if (j + 1 < g) s.neighbours.push_back(s.id + g);
      if (u(rng) < 0.7) {
        const Eigen::Vector3d n = Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, 1).normalized();
        const double depth = 2 + 8 * u(rng);
        const Eigen::Vector3d ray = planes::Intrinsics::of(c.cam).unproject(s.centroid, 1);
        const double d = -depth * n.dot(ray);
        for (int k = 0; k < 20; ++k) {
          data::DepthSample x;
          x.superpixel = s.id;
          x.xy = {x0 + u(rng) * (x1 - x0), y0 + u(rng) * (y1 - y0)};
          const Eigen::Vector3d r = planes::Intrinsics::of(c.cam).unproject(x.xy, 1);
          x.depth = -d / n.dot(r) * (1 + noise(rng));
          c.real.samples.push_back(x);
        }
      }
      v.superpixels.push_back(std::move(s));
    }
  c.synthetic = depth_synthesis::synthesize_depth(v, c.real, {});
  return c;
}

const Case& cached(int count) {
  static std::map<int, Case> cases;
  auto it = cases.find(count);
  if (it == cases.end()) it = cases.emplace(count, make_case(count)).first;
  return it->second;
}

void BM_DepthSynthesis(benchmark::State& state) {
  const Case& c = cached(static_cast<int>(state.range(0)));
  depth_synthesis::SynthesisStats st;
  for (auto _ : state) {
    auto out = depth_synthesis::synthesize_depth(c.view, c.real, {}, &st);
    benchmark::DoNotOptimize(out);
  }
  state.counters["superpixels"] = static_cast<double>(c.view.superpixels.size());
  state.counters["filled"] = st.filled;
  state.counters["Mpx"] = kSize * kSize / 1e6;
}

void BM_Planes(benchmark::State& state) {
  const Case& c = cached(static_cast<int>(state.range(0)));
  planes::PlaneStats st;
  for (auto _ : state) {
    auto out = planes::estimate_planes(c.view, c.synthetic, c.cam, {}, &st);
    benchmark::DoNotOptimize(out);
  }
  state.counters["superpixels"] = static_cast<double>(c.view.superpixels.size());
  state.counters["valid"] = st.valid;
  state.counters["Mpx"] = kSize * kSize / 1e6;
}

}  // namespace

BENCHMARK(BM_DepthSynthesis)->Arg(1500)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Planes)->Arg(1500)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
