// Seconds per 1-Mpixel view of the selective-IBR preprocessing steps
// (goal: all of preprocessing <= 30 s per view on 2 cores). Synthetic
// inputs: a smooth random colour image, a random point cloud seen by the
// view, and optionally a mesh of a few thousand triangles.
#include "ibrflow/depth_samples/depth_samples.h"
#include "ibrflow/segment_slic/slic.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

using namespace ibrflow;

namespace {

constexpr int kW = 1200, kH = 834;  // 1.0 Mpixel

cv::Mat test_image() {
  cv::Mat small(kH / 20, kW / 20, CV_8UC3), img, noise(kH, kW, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(small, cv::RNG::UNIFORM, 0, 256);
  cv::resize(small, img, {kW, kH}, 0, 0, cv::INTER_LINEAR);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 16);
  return img + noise;
}

data::Scene test_scene(int points, bool mesh) {
  data::Scene s;
  data::Camera c;
  c.name = "v";
  c.width = kW, c.height = kH, c.fx = c.fy = 1000, c.cx = kW / 2.0, c.cy = kH / 2.0;
  s.cameras.push_back(c);
  cv::RNG rng(3);
  for (int i = 0; i < points; ++i) {
    data::ScenePoint p;
    const double z = rng.uniform(2.0, 8.0);
    p.X = {rng.uniform(-0.6, 0.6) * z, rng.uniform(-0.42, 0.42) * z, z};
    p.track = {{0, {0, 0}}};
    s.points.push_back(p);
  }
  if (mesh) {
    // A 60x40 height field of 4800 triangles across the view.
    data::TriMesh m;
    const int nx = 60, ny = 40;
    for (int y = 0; y <= ny; ++y)
      for (int x = 0; x <= nx; ++x)
        m.vertices.push_back({-4.0 + 8.0 * x / nx, -3.0 + 6.0 * y / ny, 5.0 + 0.5 * std::sin(x * 0.3 + y * 0.2)});
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const int a = y * (nx + 1) + x;
        m.faces.push_back({a, a + 1, a + nx + 2});
        m.faces.push_back({a, a + nx + 2, a + nx + 1});
      }
    s.mesh = m;
  }
  return s;
}

void BM_SlicPerMegapixelView(benchmark::State& st) {
  const cv::Mat img = test_image();
  segment_slic::SlicParams p;
  p.count = static_cast<int>(st.range(0));
  std::size_t k = 0;
  for (auto _ : st) k = segment_slic::segment(img, p).superpixels.size();
  st.counters["superpixels"] = static_cast<double>(k);
  st.counters["Mpixel"] = kW * kH / 1e6;
}
BENCHMARK(BM_SlicPerMegapixelView)->Arg(1500)->Arg(3000)->Unit(benchmark::kSecond)->UseRealTime();

void BM_DepthSamplesPerMegapixelView(benchmark::State& st) {
  const data::Scene s = test_scene(static_cast<int>(st.range(0)), st.range(1) != 0);
  segment_slic::SlicParams sp;
  const data::SuperpixelView v = segment_slic::segment(test_image(), sp);
  const auto lists = depth_samples::points_per_view(s, depth_samples::Visibility::Track);
  depth_samples::DepthSampleParams p;
  std::size_t n = 0;
  for (auto _ : st) {
    const cv::Mat depth = s.mesh ? depth_samples::rasterize_depth(*s.mesh, s.cameras[0], p.min_depth) : cv::Mat();
    n = depth_samples::samples_for_view(s, 0, lists[0], v.labels, static_cast<int>(v.superpixels.size()), p, depth)
            .samples.size();
  }
  st.counters["samples"] = static_cast<double>(n);
}
BENCHMARK(BM_DepthSamplesPerMegapixelView)
    ->Args({100'000, 0})
    ->Args({100'000, 1})
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
