#include "ibrflow/jobs.h"

#include "ibrflow/provenance.h"
#include "ibrflow/validate.h"
#include "node_context.h"
#include "plan.h"

namespace ibrflow {
namespace {

struct Prepared {
  Graph g;
  Plan plan;
  std::map<std::string, std::string> keys;
  const GraphNode* node = nullptr;
  const NodeType* type = nullptr;
  std::map<std::string, std::map<std::string, Artifact>> upstream;  // node -> outputs
  std::vector<std::string> missing;                                 // upstream nodes not in the cache
};

Prepared prepare(const Registry& reg, Cache& cache, const Graph& graph, const std::string& node,
                 const std::map<std::string, std::string>* keys = nullptr) {
  Prepared p;
  p.g = graph;
  if (auto v = validate_graph(p.g, reg); !v.ok()) throw GraphInvalid(v.summary());
  p.plan = make_plan(p.g, reg);
  p.node = p.g.find_node(node);
  if (!p.node) throw GraphInvalid("graph '" + p.g.id + "' has no node '" + node + "'");
  p.type = p.plan.types.at(node);
  if (keys) {
    p.keys = *keys;
  } else {
    const std::set<std::string> needed = ancestors_of(p.plan, {node});
    p.keys = compute_keys(p.g, p.plan, &needed);
  }
  if (auto it = p.plan.in_links.find(node); it != p.plan.in_links.end())
    for (const Link* l : it->second) {
      const std::string& up = l->from.node;
      if (p.upstream.count(up) || std::find(p.missing.begin(), p.missing.end(), up) != p.missing.end()) continue;
      if (auto hit = cache.lookup(p.plan.types.at(up)->id, p.keys.at(up)))
        p.upstream[up] = std::move(*hit);
      else
        p.missing.push_back(up);
    }
  return p;
}

InputMap inputs_of(const Prepared& p) {
  InputMap in;
  if (auto it = p.plan.in_links.find(p.node->id); it != p.plan.in_links.end())
    for (const Link* l : it->second) in[l->to.port].push_back(&p.upstream.at(l->from.node).at(l->from.port));
  return in;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "'" : ", '") + x + "'";
  return s;
}

}  // namespace

JobGraph job_graph(const Registry& reg, const Graph& graph, const std::vector<std::string>& targets) {
  Graph g = graph;
  if (auto v = validate_graph(g, reg); !v.ok()) throw GraphInvalid(v.summary());
  const Plan plan = make_plan(g, reg);
  std::vector<std::string> t = targets;
  for (const auto& id : t)
    if (!g.find_node(id)) throw GraphInvalid("graph '" + g.id + "' has no node '" + id + "'");
  if (t.empty())
    for (const auto& n : g.nodes)
      if (!plan.downstream.count(n.id)) t.push_back(n.id);
  const std::set<std::string> needed = ancestors_of(plan, t);
  JobGraph j;
  j.keys = compute_keys(g, plan, &needed);
  for (const GraphNode* n : plan.order) {
    if (!needed.count(n->id)) continue;
    j.order.push_back(n->id);
    j.types[n->id] = plan.types.at(n->id);
    std::vector<std::string>& up = j.upstream[n->id];
    if (auto it = plan.in_links.find(n->id); it != plan.in_links.end())
      for (const Link* l : it->second)
        if (std::find(up.begin(), up.end(), l->from.node) == up.end()) up.push_back(l->from.node);
    const NodeType& t = *j.types[n->id];
    if (!t.chunking || t.chunking->same_items_as.empty()) continue;
    std::vector<const Link*> feeds;
    if (auto it = plan.in_links.find(n->id); it != plan.in_links.end())
      for (const Link* l : it->second)
        if (l->to.port == t.chunking->same_items_as) feeds.push_back(l);
    if (feeds.size() == 1 && plan.types.at(feeds[0]->from.node)->chunking) j.items_from[n->id] = feeds[0]->from.node;
  }
  return j;
}

std::optional<ChunkStatus> chunk_status(const Registry& reg, Cache& cache, const Graph& g, const std::string& node,
                                        int chunk_size, const std::map<std::string, std::string>* keys,
                                        std::optional<int> known_items) {
  const Prepared p = prepare(reg, cache, g, node, keys);
  if (!p.type->chunking) return ChunkStatus{};
  if (!known_items && !p.missing.empty()) return std::nullopt;
  const int items =
      known_items ? *known_items : p.type->chunking->items(inputs_of(p), resolve_params(p.g, *p.node, *p.type));
  ChunkStatus s;
  s.items = items;
  const auto chunks = plan_chunks(*p.type->chunking, items, chunk_size);
  s.count = static_cast<int>(chunks.size());
  for (const ChunkRange& c : chunks)
    if (!cache.lookup(chunk_entry_type(*p.type), chunk_key(p.keys.at(node), c))) s.missing.push_back(c.index);
  return s;
}

JobResult run_job(const Registry& reg, Cache& cache, const Graph& graph, const JobSpec& job, const RunOptions& opt) {
  const Prepared p = prepare(reg, cache, graph, job.node);
  const NodeType& t = *p.type;
  if (job.part != JobSpec::Part::Whole && !t.chunking)
    throw GraphInvalid("node '" + job.node + "' (" + t.id + ") is not chunked: run it whole (no --chunk, no --merge)");
  if (!p.missing.empty())
    throw JobNotReady("node '" + job.node + "' needs upstream node" + (p.missing.size() > 1 ? "s " : " ") +
                      joined(p.missing) + ", not in cache '" + cache.root().string() +
                      "': their jobs have not finished, or failed");
  const InputMap inputs = inputs_of(p);
  const std::string& key = p.keys.at(job.node);
  const RunInfo run{opt.run_id.empty() ? new_run_id() : opt.run_id, utc_now()};
  CancelToken own;
  const CancelToken& cancel = opt.cancel ? *opt.cancel : own;
  const bool replace = opt.force.count(job.node) > 0;
  JobResult res;
  res.stats.node = job.node;
  res.stats.type = t.id;
  res.stats.key = key;
  cache.clean_staging();
  NodeRun r;
  const std::function<void(double, const std::string&)> no_progress;
  if (job.part == JobSpec::Part::Whole) {
    r = leased_entry(cache, t.id, key, replace, cancel, opt.lease_wait_s,
                     [&] { return run_node(p.g, *p.node, t, key, cache, run, inputs, cancel, no_progress, replace); });
  } else {
    int items = 0;
    try {
      items = t.chunking->items(inputs, resolve_params(p.g, *p.node, t));
    } catch (const std::exception& e) {
      throw JobNotReady("node '" + job.node + "': cannot count its " + t.chunking->doc + ": " + e.what());
    }
    const std::vector<ChunkRange> chunks = plan_chunks(*t.chunking, items, job.chunk_size);
    res.chunks = static_cast<int>(chunks.size());
    if (job.part == JobSpec::Part::Chunk) {
      if (job.chunk < 0 || job.chunk >= res.chunks) {
        // A job array sized before the item count was known may run past it.
        res.stats.state = NodeState::Done;
        res.note = "chunk " + std::to_string(job.chunk) + " of a node with " + std::to_string(res.chunks) +
                   " chunks: nothing to do";
        return res;
      }
      const ChunkRange& ch = chunks[static_cast<std::size_t>(job.chunk)];
      r = run_one_chunk(p.g, *p.node, t, key, cache, run, inputs, cancel, no_progress, replace, ch, opt.lease_wait_s);
      res.stats.key = chunk_key(key, ch);
    } else {
      std::vector<std::map<std::string, Artifact>> outs;
      std::vector<std::string> absent;
      double wall = 0, cpu = 0;
      for (const ChunkRange& ch : chunks) {
        auto hit = cache.lookup(chunk_entry_type(t), chunk_key(key, ch));
        if (!hit) {
          absent.push_back(std::to_string(ch.index));
          continue;
        }
        const json& prod = hit->begin()->second.meta().value("producer", json::object());
        wall += prod.value("wall_s", 0.0), cpu += prod.value("cpu_s", 0.0);
        outs.push_back(std::move(*hit));
      }
      if (!absent.empty())
        throw JobNotReady("node '" + job.node + "': chunk" + (absent.size() > 1 ? "s " : " ") + joined(absent) +
                          " of " + std::to_string(chunks.size()) + " not in the cache: their jobs have not finished");
      r = merge_chunks(p.g, *p.node, t, key, cache, run, inputs, cancel, no_progress, replace, outs, chunks.front(),
                       wall, cpu, opt.lease_wait_s);
    }
  }
  res.stats.state = r.state == NodeState::Done && r.cached ? NodeState::Cached : r.state;
  res.stats.cache_hit = r.cached;
  res.stats.error = r.error;
  res.stats.wall_s = r.wall_s;
  res.stats.cpu_s = r.cpu_s;
  res.stats.peak_rss_mb = r.peak_rss_mb;
  for (const auto& [port, a] : r.outputs) res.stats.outputs[port] = a.dir();
  return res;
}

}  // namespace ibrflow
