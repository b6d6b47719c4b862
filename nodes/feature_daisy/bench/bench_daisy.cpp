// DAISY cost on a textured image of `width` x 3/4 width: the blurred layers
// (the goal: <= 0.5 s per Mpixel on 2 cores) and one full descriptor per
// pixel sampled from them (what a dense comparison costs on top).
#include "ibrflow/feature_daisy/daisy.h"

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <vector>

namespace {

using namespace ibrflow::feature_daisy;

cv::Mat image(int w) {
  cv::Mat t(w * 3 / 4, w, CV_32F);
  cv::RNG rng(1);
  rng.fill(t, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(t, t, {0, 0}, 1.5);
  return t;
}

void BM_Layers(benchmark::State& state) {
  const cv::Mat img = image(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(compute_layers(img, DaisyOptions{}));
  state.counters["Mpx"] = static_cast<double>(img.total()) / 1e6;
}

void BM_DenseDescriptors(benchmark::State& state) {
  const cv::Mat img = image(static_cast<int>(state.range(0)));
  const DaisyLayers d = compute_layers(img, DaisyOptions{});
  const int n = descriptor_size(d.options);
  for (auto _ : state)
    tbb::parallel_for(0, img.rows, [&](int y) {
      std::vector<float> v(static_cast<std::size_t>(n));
      for (int x = 0; x < img.cols; ++x) {
        descriptor(d, x, y, 0, v.data());
        benchmark::DoNotOptimize(v.data());
      }
    });
  state.counters["Mpx"] = static_cast<double>(img.total()) / 1e6;
}

}  // namespace

BENCHMARK(BM_Layers)->Arg(256)->Arg(1155)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DenseDescriptors)->Arg(1155)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
