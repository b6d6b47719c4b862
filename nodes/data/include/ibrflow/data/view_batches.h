// Runs per-view work in parallel while the node thread keeps control of
// cancellation, progress and writing: views are computed a batch at a time
// with TBB, then handed to `consume` in view order on the calling thread.
// A batch is as wide as the thread pool, so memory stays at a few views.
#pragma once

#include "ibrflow/node.h"

#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ibrflow::data {

// Views [range.first, range.second), e.g. a chunk's (NodeContext::item_range).
template <class Result, class Compute, class Consume>
void for_each_view_batched(NodeContext& ctx, std::pair<int, int> range, const std::string& verb, Compute&& compute,
                           Consume&& consume) {
  const int width = std::max(1, tbb::info::default_concurrency());
  const int views = range.second - range.first;
  for (int first = range.first; first < range.second; first += width) {
    ctx.check_cancel();
    const int n = std::min(width, range.second - first);
    std::vector<std::optional<Result>> batch(static_cast<std::size_t>(n));
    tbb::parallel_for(0, n, [&](int k) { batch[static_cast<std::size_t>(k)].emplace(compute(first + k)); });
    for (int k = 0; k < n; ++k) {
      consume(first + k, std::move(*batch[static_cast<std::size_t>(k)]));
      batch[static_cast<std::size_t>(k)].reset();
    }
    const int done = first + n - range.first;
    ctx.progress(views > 0 ? static_cast<double>(done) / views : 1.0,
                 verb + " " + std::to_string(done) + "/" + std::to_string(views) + " views");
  }
}

template <class Result, class Compute, class Consume>
void for_each_view_batched(NodeContext& ctx, int views, const std::string& verb, Compute&& compute, Consume&& consume) {
  for_each_view_batched<Result>(ctx, std::pair<int, int>{0, views}, verb, std::forward<Compute>(compute),
                                std::forward<Consume>(consume));
}

}  // namespace ibrflow::data
