#include "ibrflow/executor.h"

#include "ibrflow/hash.h"
#include "ibrflow/provenance.h"
#include "ibrflow/validate.h"
#include "node_context.h"
#include "plan.h"
#include "run_stats.h"

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>

namespace ibrflow {

std::string_view to_string(NodeState s) {
  switch (s) {
    case NodeState::Pending:
      return "pending";
    case NodeState::Cached:
      return "cached";
    case NodeState::Running:
      return "running";
    case NodeState::Done:
      return "done";
    case NodeState::Failed:
      return "failed";
    case NodeState::Skipped:
      return "skipped";
    case NodeState::Cancelled:
      return "cancelled";
  }
  return "?";
}

bool RunResult::ok() const {
  if (cancelled) return false;
  for (const auto& n : nodes)
    if (n.state != NodeState::Done && n.state != NodeState::Cached) return false;
  return true;
}

const NodeStats* RunResult::find(const std::string& node) const {
  for (const auto& n : nodes)
    if (n.node == node) return &n;
  return nullptr;
}

json RunResult::to_json(const Graph& g) const {
  json nodes_j = json::array();
  for (const auto& n : nodes) {
    json outs = json::object();
    for (const auto& [p, d] : n.outputs) outs[p] = d.string();
    json o = {{"node", n.node},
              {"type", n.type},
              {"key", n.key},
              {"state", to_string(n.state)},
              {"cache_hit", n.cache_hit},
              {"wall_s", n.wall_s},
              {"cpu_s", n.cpu_s},
              {"peak_rss_mb", n.peak_rss_mb},
              {"rss_growth_mb", n.rss_growth_mb},
              {"outputs", outs}};
    if (!n.error.empty()) o["error"] = n.error;
    nodes_j.push_back(o);
  }
  return {{"ibrflow_run_report", 1},
          {"graph", g.id},
          {"run_id", run_id},
          {"host", this_machine().host},
          {"ok", ok()},
          {"cancelled", cancelled},
          {"wall_s", wall_s},
          {"peak_rss_mb", peak_rss_mb()},
          {"nodes", nodes_j}};
}

std::map<std::string, std::string> Executor::keys(const Graph& g) const { return compute_keys(g, make_plan(g, reg_)); }

RunResult Executor::run(const Graph& graph, const RunOptions& opt, const EventFn& on_event) {
  const auto t0 = std::chrono::steady_clock::now();
  Graph g = graph;
  if (auto v = validate_graph(g, reg_); !v.ok()) throw GraphInvalid(v.summary());
  const Plan plan = make_plan(g, reg_);
  for (const auto& t : opt.targets)
    if (!g.find_node(t)) throw GraphInvalid("unknown target node '" + t + "'");
  for (const auto& t : opt.force)
    if (!g.find_node(t)) throw GraphInvalid("unknown node '" + t + "' to force");
  std::vector<std::string> targets = opt.targets;
  if (targets.empty())
    for (const auto& n : g.nodes)
      if (!plan.downstream.count(n.id)) targets.push_back(n.id);
  // Only the targets' ancestors matter: nodes outside are neither keyed (no
  // input files hashed) nor looked up.
  const std::set<std::string> needed = ancestors_of(plan, targets);
  const RunInfo run{opt.run_id.empty() ? new_run_id() : opt.run_id, utc_now()};
  CancelToken own_cancel;
  CancelToken& cancel = opt.cancel ? *opt.cancel : own_cancel;
  std::map<std::string, std::string> keys;
  try {
    // Hashing inputs can take long (a big capture): Ctrl-C must stop it.
    keys = compute_keys(g, plan, &needed, [&] { return cancel.cancelled(); });
  } catch (const Cancelled&) {
    RunResult res;
    res.cancelled = true;
    res.run_id = run.run_id;
    res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }

  Lease lease(cache_.root(), opt.force_unlock);
  cache_.clean_staging();

  // Re-timing: a timed node's cached figures from another run are measured
  // again; an entry of this run is kept, and the demand walk reuses its
  // lookup (which verified every file) rather than verifying it twice.
  std::vector<std::string> seeds(opt.force.begin(), opt.force.end());
  std::map<std::string, std::map<std::string, Artifact>> this_run;
  if (opt.retime)
    for (const auto& id : needed)
      if (plan.types.at(id)->timed && !opt.force.count(id))
        if (auto hit = cache_.lookup(plan.types.at(id)->id, keys.at(id)); hit && !hit->empty()) {
          const json& meta = hit->begin()->second.meta();
          const json producer = meta.contains("producer") ? meta["producer"] : json::object();
          if (producer.is_object() && producer.value("run_id", std::string()) == run.run_id) {
            this_run.emplace(id, std::move(*hit));
          } else {
            seeds.push_back(id);
          }
        }
  // A forced node recomputes, and so does everything it feeds up to the targets.
  std::set<std::string> forced;
  for (std::vector<std::string> down(seeds); !down.empty();) {
    const std::string id = down.back();
    down.pop_back();
    if (!needed.count(id) || !forced.insert(id).second) continue;
    if (auto it = plan.downstream.find(id); it != plan.downstream.end())
      for (const auto& d : it->second) down.push_back(d);
  }

  // Demand: walk up from the targets; a cached node cuts off its ancestors.

  std::map<std::string, NodeStats> stats;
  std::map<std::string, std::map<std::string, Artifact>> results;
  std::set<std::string> to_compute;
  std::vector<std::string> stack(targets.begin(), targets.end());
  while (!stack.empty()) {
    const std::string id = stack.back();
    stack.pop_back();
    if (stats.count(id)) continue;
    const GraphNode& n = *g.find_node(id);
    NodeStats& s = stats[id];
    s.node = id;
    s.type = n.type;
    s.key = keys.at(id);
    if (!forced.count(id)) {
      auto hit = this_run.count(id) ? std::optional(std::move(this_run.at(id))) : cache_.lookup(n.type, s.key);
      if (hit) {
        s.state = NodeState::Cached;
        s.cache_hit = true;
        for (const auto& [port, a] : *hit) s.outputs[port] = a.dir();
        results[id] = std::move(*hit);
        continue;
      }
    }
    to_compute.insert(id);
    if (plan.in_links.count(id))
      for (const Link* l : plan.in_links.at(id)) stack.push_back(l->from.node);
  }

  std::mutex mu;  // guards stats, results and events
  auto emit = [&](RunEvent::Kind k, const NodeStats& s, double f = 0, const std::string& m = {}) {
    if (on_event) on_event(RunEvent{k, &s, f, m});
  };
  for (const auto& [id, s] : stats)
    if (s.cache_hit) emit(RunEvent::Kind::Finished, s);

  std::map<std::string, std::atomic<int>> waiting;
  for (const auto& id : to_compute) {
    int deps = 0;
    if (plan.in_links.count(id))
      for (const Link* l : plan.in_links.at(id)) deps += to_compute.count(l->from.node) ? 1 : 0;
    waiting[id].store(deps);
  }

  const int jobs = opt.jobs > 0 ? opt.jobs : static_cast<int>(oneapi::tbb::info::default_concurrency());
  oneapi::tbb::global_control limit(oneapi::tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(std::max(1, jobs)));
  oneapi::tbb::task_group tg;
  std::function<void(const std::string&)> launch;

  // Ready nodes start in readiness order; an exclusive one waits for the
  // running ones to finish and holds back the rest until it is done. The
  // gate is here, not a lock in the node, because a blocked task would still
  // hold one of the run's threads.
  std::deque<std::string> ready;
  int running = 0;
  bool exclusive_running = false;
  auto dispatch = [&] {
    // Called with mu held.
    while (!ready.empty() && !exclusive_running) {
      const std::string id = ready.front();
      const bool exclusive = plan.types.at(id)->exclusive;
      if (exclusive && running > 0) break;
      ready.pop_front();
      ++running;
      exclusive_running = exclusive;
      tg.run([&, id] { launch(id); });
    }
  };
  auto finish_node = [&](const std::string& id) {
    // Called with mu held: release or skip dependents.
    --running;
    if (plan.types.at(id)->exclusive) exclusive_running = false;
    for (const auto& d : plan.downstream.count(id) ? plan.downstream.at(id) : std::vector<std::string>{}) {
      if (!to_compute.count(d)) continue;
      if (--waiting[d] == 0) ready.push_back(d);
    }
    dispatch();
  };

  launch = [&](const std::string& id) {
    const GraphNode& n = *g.find_node(id);
    const NodeType& t = *plan.types.at(id);
    NodeStats* s;
    std::map<std::string, std::vector<const Artifact*>> inputs;
    std::string blocked;
    {
      std::lock_guard lk(mu);
      s = &stats[id];
      if (plan.in_links.count(id))
        for (const Link* l : plan.in_links.at(id)) {
          const NodeStats& up = stats[l->from.node];
          if (up.state != NodeState::Done && up.state != NodeState::Cached) {
            blocked = "upstream node '" + l->from.node + "' " + std::string(to_string(up.state));
            break;
          }
          inputs[l->to.port].push_back(&results[l->from.node].at(l->from.port));
        }
      if (blocked.empty() && cancel.cancelled()) blocked = "cancelled before start";
      if (!blocked.empty()) {
        s->state = cancel.cancelled() ? NodeState::Cancelled : NodeState::Skipped;
        s->error = blocked;
        emit(RunEvent::Kind::Finished, *s);
        finish_node(id);
        return;
      }
      s->state = NodeState::Running;
      emit(RunEvent::Kind::Started, *s);
    }
    auto on_progress = [&, s](double f, const std::string& m) {
      std::lock_guard lk(mu);
      emit(RunEvent::Kind::Progress, *s, f, m);
    };
    const bool replace = forced.count(id) > 0;
    NodeRun r = t.chunking && opt.chunk_size > 0
                    ? run_chunked(g, n, t, keys.at(id), cache_, run, inputs, cancel, on_progress, replace,
                                  opt.chunk_size, opt.lease_wait_s)
                    : leased_entry(cache_, t.id, keys.at(id), replace, cancel, opt.lease_wait_s, [&] {
                        return run_node(g, n, t, keys.at(id), cache_, run, inputs, cancel, on_progress, replace);
                      });
    std::lock_guard lk(mu);
    s->state = r.state == NodeState::Done && r.cached ? NodeState::Cached : r.state;
    s->cache_hit = r.cached;
    s->error = r.error;
    s->wall_s = r.wall_s;
    s->cpu_s = r.cpu_s;
    s->peak_rss_mb = r.peak_rss_mb;
    s->rss_growth_mb = r.rss_growth_mb;
    if (r.state == NodeState::Done) {
      for (const auto& [port, a] : r.outputs) s->outputs[port] = a.dir();
      results[id] = std::move(r.outputs);
    }
    emit(RunEvent::Kind::Finished, *s);
    finish_node(id);
  };

  {
    std::vector<std::string> roots;
    for (const auto& id : to_compute)
      if (waiting[id].load() == 0) roots.push_back(id);
    {
      std::lock_guard lk(mu);
      ready.assign(roots.begin(), roots.end());
      dispatch();
    }
    tg.wait();
  }

  RunResult res;
  for (const GraphNode* n : plan.order)
    if (stats.count(n->id)) res.nodes.push_back(stats[n->id]);
  res.cancelled = cancel.cancelled();
  res.run_id = run.run_id;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace ibrflow
