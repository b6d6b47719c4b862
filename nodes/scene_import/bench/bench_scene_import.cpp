// Import of the Sceaux castle model (11 views, 9011 points, SIMPLE_RADIAL):
// parsing + undistortion of every observation + image checks, with and
// without reading and undistorting the images. Skips when ../shared is absent.
#include "ibrflow/scene_import/import.h"

#include <benchmark/benchmark.h>

#include <filesystem>

namespace {

namespace fs = std::filesystem;
using namespace ibrflow::scene_import;

const fs::path kCastle = fs::path(IBRFLOW_SHARED_DIR) / "data" / "sceaux-castle";

void import_castle(benchmark::State& st, const char* model, bool images) {
  if (!fs::exists(kCastle / model)) {
    st.SkipWithError("castle data not found (../shared is absent)");
    return;
  }
  ImportOptions o;
  o.load_images = images;
  std::size_t points = 0;
  for (auto _ : st) {
    const Imported r = import_scene(kCastle / model, o);
    points = r.scene.points.size();
    benchmark::DoNotOptimize(r.scene.points.data());
  }
  st.counters["points"] = static_cast<double>(points);
}

void BM_CastleBinary(benchmark::State& st) { import_castle(st, "sparse/0", false); }
void BM_CastleText(benchmark::State& st) { import_castle(st, "sparse-txt", false); }
void BM_CastleBinaryWithImages(benchmark::State& st) { import_castle(st, "sparse/0", true); }

BENCHMARK(BM_CastleBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CastleText)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CastleBinaryWithImages)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
