// Chunked nodes (Meshroom's parallelization): each chunk is a cache entry of
// its own, so a failed or cancelled chunk is the only one computed again,
// and every entry is computed under its lease, so processes sharing one
// cache (cluster jobs on a shared file system) never compute one twice.
#include "ibrflow/hash.h"
#include "ibrflow/validate.h"
#include "node_context.h"
#include "run_stats.h"

#include <oneapi/tbb/task_group.h>

#include <chrono>
#include <mutex>
#include <thread>

namespace ibrflow {

std::vector<ChunkRange> plan_chunks(int items, int chunk_size) {
  std::vector<ChunkRange> out;
  const int block = std::max(1, chunk_size);
  const int count = items <= 0 ? 1 : (items + block - 1) / block;
  for (int i = 0; i < count; ++i)
    out.push_back({i, count, std::min(items, i * block), std::min(items, (i + 1) * block), std::max(0, items)});
  return out;
}

std::vector<ChunkRange> plan_chunks(const Chunking& c, int items, int chunk_size) {
  return plan_chunks(items, chunk_size > 0 ? chunk_size : c.block);
}

std::string chunk_key(const std::string& node_key, const ChunkRange& c) {
  return Sha256()
      .update("ibrflow-chunk-1\nnode=" + node_key + "\nitems=" + std::to_string(c.items) +
              "\nbegin=" + std::to_string(c.begin) + "\nend=" + std::to_string(c.end) + "\n")
      .hex();
}

std::string chunk_entry_type(const NodeType& t) { return t.id + "@chunks"; }

NodeRun leased_entry(const Cache& cache, const std::string& type, const std::string& key, bool replace,
                     const CancelToken& cancel, double max_wait_s, const std::function<NodeRun()>& compute) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    std::string holder;
    if (auto lease = EntryLease::try_acquire(cache.root(), type, key, &holder)) {
      if (!replace)
        if (auto hit = cache.lookup(type, key)) {
          NodeRun r;
          r.state = NodeState::Done;
          r.cached = true;
          r.outputs = std::move(*hit);
          return r;
        }
      return compute();
    }
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    NodeRun r;
    if (cancel.cancelled()) {
      r.state = NodeState::Cancelled;
      r.error = "cancelled while waiting for " + holder + ", which computes cache entry " + type + "/" + key;
      return r;
    }
    if (waited > max_wait_s) {
      r.error = "cache entry " + type + "/" + key + " is still being computed by " + holder + " after " +
                std::to_string(static_cast<int>(waited)) + " s of waiting";
      return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

NodeRun run_one_chunk(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                      const RunInfo& run, const InputMap& inputs, const CancelToken& cancel,
                      const std::function<void(double, const std::string&)>& on_progress, bool replace,
                      const ChunkRange& ch, double max_wait_s) {
  const std::string type = chunk_entry_type(t), ck = chunk_key(key, ch);
  return leased_entry(cache, type, ck, replace, cancel, max_wait_s, [&] {
    NodeRunSpec spec;
    spec.chunk = &ch;
    spec.entry_type = type;
    spec.entry_info = {{"chunk_of", key}, {"chunk", {{"index", ch.index}, {"count", ch.count}}}};
    return run_node(g, n, t, ck, cache, run, inputs, cancel, on_progress, replace, spec);
  });
}

NodeRun merge_chunks(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                     const RunInfo& run, const InputMap& inputs, const CancelToken& cancel,
                     const std::function<void(double, const std::string&)>& on_progress, bool replace,
                     const std::vector<std::map<std::string, Artifact>>& outs, const ChunkRange& first, double wall_s,
                     double cpu_s, double max_wait_s) {
  // The merge is an entry of its own, under the node's lease.
  const RunFn merge = [&](NodeContext& ctx) { t.chunking->merge(ctx, outs); };
  NodeRunSpec spec;
  spec.body = &merge;
  spec.extra_wall_s = wall_s, spec.extra_cpu_s = cpu_s;
  spec.chunks = {{"count", first.count}, {"items", first.items}, {"size", first.end - first.begin}};
  spec.entry_info = {{"chunks", first.count}};
  return leased_entry(cache, t.id, key, replace, cancel, max_wait_s,
                      [&] { return run_node(g, n, t, key, cache, run, inputs, cancel, on_progress, replace, spec); });
}

NodeRun run_chunked(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                    const RunInfo& run, const std::map<std::string, std::vector<const Artifact*>>& inputs,
                    const CancelToken& cancel, const std::function<void(double, const std::string&)>& on_progress,
                    bool replace, int chunk_size, double max_wait_s) {
  const Chunking& c = *t.chunking;
  const std::string where = "graph '" + g.id + "', node '" + n.id + "' (" + t.id + "): ";
  NodeRun failed;
  int items = 0;
  try {
    items = c.items(inputs, resolve_params(g, n, t));
  } catch (const std::exception& e) {
    failed.error = where + "cannot count its " + (c.doc.empty() ? "items" : c.doc) + ": " + e.what();
    return failed;
  }
  const std::vector<ChunkRange> chunks = plan_chunks(c, items, chunk_size);
  std::vector<NodeRun> runs(chunks.size());
  std::mutex mu;
  std::vector<double> fraction(chunks.size(), 0.0);
  oneapi::tbb::task_group tg;
  for (std::size_t i = 0; i < chunks.size(); ++i)
    tg.run([&, i] {
      const ChunkRange& ch = chunks[i];
      auto prog = [&, i](double f, const std::string& m) {
        std::lock_guard lk(mu);
        fraction[i] = f;
        double sum = 0;
        for (double v : fraction) sum += v;
        if (on_progress) on_progress(0.95 * sum / static_cast<double>(chunks.size()), m);
      };
      runs[i] = run_one_chunk(g, n, t, key, cache, run, inputs, cancel, prog, replace, ch, max_wait_s);
    });
  tg.wait();
  double wall = 0, cpu = 0;
  for (const NodeRun& r : runs) {
    if (r.state != NodeState::Done) {
      NodeRun out = r;  // the first chunk that failed says why
      out.outputs.clear();
      return out;
    }
    if (!r.cached) wall += r.wall_s, cpu += r.cpu_s;
  }
  std::vector<std::map<std::string, Artifact>> outs;
  for (NodeRun& r : runs) outs.push_back(std::move(r.outputs));
  NodeRun m = merge_chunks(g, n, t, key, cache, run, inputs, cancel, on_progress, replace, outs, chunks.front(), wall,
                           cpu, max_wait_s);
  if (m.state == NodeState::Done && !m.cached) m.wall_s += wall, m.cpu_s += cpu;
  return m;
}

}  // namespace ibrflow
