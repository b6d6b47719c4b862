// `ibrflow submit GRAPH --engine slurm`, `ibrflow status DIR`, `ibrflow
// cancel DIR`: the graph as cluster jobs (Meshroom's farm submitters). A
// node becomes one job, a chunked node a job array (its chunks) and a merge
// job, chained by afterok in graph order; every job is `ibrflow run-chunk`
// against one cache on a shared file system, so the same graph file runs
// locally or on the cluster unchanged. A chunked node's array size is known
// only once its inputs exist: nodes past such a point wait for a small
// continuation job that plans and submits them then (`submit --continue`).
#include "cli.h"
#include "run_common.h"
#include "slurm.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/jobs.h"

#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <functional>
#include <iostream>
#include <set>

namespace ibrflow::cli {
namespace {

constexpr const char* kSubmissionFile = "submission.json";

json load_submission(const fs::path& dir) {
  const fs::path f = dir / kSubmissionFile;
  try {
    json j = json::parse(read_file(f));
    if (!j.is_object() || j.value("ibrflow_submission", 0) != 1) throw std::runtime_error("not an ibrflow submission");
    return j;
  } catch (const std::exception& e) {
    throw CliError(kUsage, "cannot read submission '" + f.string() + "': " + e.what());
  }
}

void save_submission(const fs::path& dir, const json& j) {
  write_text_or_fail(dir / kSubmissionFile, j.dump(2) + "\n", "submission record");
}

fs::path self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("ibrflow") : p;
}

std::vector<std::string> ibrflow_argv(const json& sub, const std::string& command) {
  std::vector<std::string> a = {sub.at("ibrflow").get<std::string>()};
  for (const auto& d : sub.at("plugin_dirs")) a.insert(a.end(), {"--plugin-dir", d.get<std::string>()});
  a.push_back(command);
  return a;
}

std::vector<std::string> run_chunk_argv(const json& sub, const std::string& node) {
  std::vector<std::string> a = ibrflow_argv(sub, "run-chunk");
  a.insert(a.end(),
           {sub.at("graph").get<std::string>(), "--cache", sub.at("cache").get<std::string>(), "--node", node});
  if (const int n = sub.at("chunk_size").get<int>(); n > 0) a.insert(a.end(), {"--chunk-size", std::to_string(n)});
  for (const auto& s : sub.at("sets")) a.insert(a.end(), {"--set", s.get<std::string>()});
  return a;
}

Graph graph_of(const Registry& reg, const json& sub) {
  std::vector<std::string> sets;
  for (const auto& s : sub.at("sets")) sets.push_back(s.get<std::string>());
  return load_for_run(reg, sub.at("graph").get<std::string>(), sets, {});
}

struct Round {
  std::vector<slurm::Job> jobs;
  std::vector<std::string> cached, deferred;
};

// The jobs of the next round. `after` entries are job names of this round,
// or "id:N" for a job an earlier round submitted.
Round plan_round(const Registry& reg, Cache& cache, const Graph& g, const json& sub, int round) {
  std::vector<std::string> targets;
  for (const auto& t : sub.at("targets")) targets.push_back(t.get<std::string>());
  const JobGraph jg = job_graph(reg, g, targets);
  const json& submitted = sub.at("nodes");
  const int chunk_size = sub.at("chunk_size").get<int>();
  const std::string partition = sub.value("partition", "");
  Round r;
  std::map<std::string, std::string> done_by;  // node -> job (name or "id:N"); "" when cached
  std::set<std::string> deferred;
  // The items of a chunked node, once its inputs are cached or it has the
  // items of a node whose items are known (JobGraph::items_from).
  std::map<std::string, int> items_of;
  std::function<std::optional<int>(const std::string&)> known_items = [&](const std::string& u) -> std::optional<int> {
    if (auto it = items_of.find(u); it != items_of.end()) return it->second;
    if (!jg.types.at(u)->chunking) return std::nullopt;
    std::optional<int> shared;
    if (auto f = jg.items_from.find(u); f != jg.items_from.end()) shared = known_items(f->second);
    const auto st = chunk_status(reg, cache, g, u, chunk_size, &jg.keys, shared);
    if (!st) return std::nullopt;
    return items_of[u] = st->items;
  };
  auto job = [&](const std::string& name, const std::string& node, const std::string& what) {
    slurm::Job j;
    j.name = name;
    j.description = what;
    j.argv = run_chunk_argv(sub, node);
    j.resources = jg.types.at(node)->resources;
    j.partition = partition;
    return j;
  };
  for (const std::string& id : jg.order) {
    const NodeType& t = *jg.types.at(id);
    if (cache.lookup(t.id, jg.keys.at(id))) {
      r.cached.push_back(id);
      done_by[id] = "";
      continue;
    }
    if (submitted.contains(id)) {  // an earlier round's job makes it
      done_by[id] = "id:" + submitted[id].get<std::string>();
      continue;
    }
    bool blocked = false, pending = false;
    std::vector<std::string> after;
    for (const auto& u : jg.upstream.at(id)) {
      if (deferred.count(u)) blocked = true;
      if (!done_by[u].empty()) pending = true, after.push_back(done_by[u]);
    }
    // A chunked node's chunks are counted from its inputs: they must exist,
    // unless the node has the items of a node whose count is known.
    std::optional<int> shared;
    if (t.chunking && pending && !blocked)
      if (auto f = jg.items_from.find(id); f != jg.items_from.end()) shared = known_items(f->second);
    if (blocked || (t.chunking && pending && !shared)) {
      deferred.insert(id);
      r.deferred.push_back(id);
      continue;
    }
    if (!t.chunking) {
      slurm::Job j = job(id, id, "node '" + id + "' (" + t.id + ")");
      j.after = after;
      j.records = id;
      r.jobs.push_back(std::move(j));
      done_by[id] = id;
      continue;
    }
    const auto st = chunk_status(reg, cache, g, id, chunk_size, &jg.keys, shared);
    items_of[id] = st->items;
    slurm::Job merge = job(id + ".merge", id, "merges the chunks of node '" + id + "' (" + t.id + ")");
    merge.argv.push_back("--merge");
    merge.records = id;
    merge.resources.cpus = 1;
    merge.resources.minutes = std::min(merge.resources.minutes, 30.0);
    merge.after = after;
    if (!st->missing.empty()) {
      slurm::Job chunks = job(id + ".chunks", id,
                              std::to_string(st->missing.size()) + " of the " + std::to_string(st->count) +
                                  " chunks of node '" + id + "' (" + t.id + ")");
      chunks.argv.insert(chunks.argv.end(), {"--chunk", "\"$SLURM_ARRAY_TASK_ID\""});
      chunks.array = st->missing;
      chunks.after = after;
      merge.after = {chunks.name};
      r.jobs.push_back(std::move(chunks));
    }
    r.jobs.push_back(std::move(merge));
    done_by[id] = id + ".merge";
  }
  if (!deferred.empty()) {
    slurm::Job c;
    c.name = "continue-" + std::to_string(round + 1);
    c.description = "plans and submits what waits for its inputs: " + std::to_string(deferred.size()) + " nodes";
    c.argv = ibrflow_argv(sub, "submit");
    c.argv.insert(c.argv.end(), {"--continue", sub.at("dir").get<std::string>()});
    c.resources = {.cpus = 1, .memory_gb = 1, .gpus = 0, .minutes = 10};
    c.partition = partition;
    for (const auto& d : deferred)
      for (const auto& u : jg.upstream.at(d))
        if (!deferred.count(u) && !done_by[u].empty() &&
            std::find(c.after.begin(), c.after.end(), done_by[u]) == c.after.end())
          c.after.push_back(done_by[u]);
    r.jobs.push_back(std::move(c));
  }
  return r;
}

std::string now_stamp() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y%m%d-%H%M%S", std::gmtime(&t));
  return b;
}

// Submits a planned round (in order: a job's dependencies come before it),
// recording each id as it goes, so a failure midway leaves a true record.
void submit_round(const fs::path& dir, json& sub, const Round& r, const std::string& graph_id) {
  fs::create_directories(dir / "jobs");
  fs::create_directories(dir / "logs");
  json round = {{"jobs", json::array()}, {"cached", r.cached}, {"deferred", r.deferred}};
  sub["rounds"].push_back(round);
  json& rec = sub["rounds"].back()["jobs"];
  std::map<std::string, std::string> id_of;
  for (const slurm::Job& j : r.jobs) {
    std::vector<std::string> after;
    for (const auto& a : j.after) after.push_back(a.rfind("id:", 0) == 0 ? a.substr(3) : id_of.at(a));
    const fs::path file = dir / "jobs" / (j.name + ".sh");
    write_text_or_fail(file, slurm::script(j, graph_id, dir / "logs"), "job script");
    ::chmod(file.c_str(), 0755);
    std::string id;
    try {
      id = slurm::submit(file, after);
    } catch (const std::exception& e) {
      save_submission(dir, sub);
      throw CliError(kCluster,
                     std::string(e.what()) + " (submission so far: " + (dir / kSubmissionFile).string() + ")");
    }
    id_of[j.name] = id;
    json jr = {{"name", j.name}, {"id", id}, {"script", file.string()}, {"after", after}, {"array", j.array}};
    rec.push_back(jr);
    if (!j.records.empty()) sub["nodes"][j.records] = id;
    save_submission(dir, sub);
    std::cerr << "ibrflow: submitted " << j.name << " as job " << id
              << (after.empty() ? std::string() : " (after " + json(after).dump() + ")") << "\n";
  }
}

// What --gpus makes of the jobs that ask for a GPU: with "no", or "auto" on
// a cluster without one, they ask for none, and their node renders with EGL
// on the CPU (llvmpipe), as a local run without a GPU does. A request for a
// GPU the cluster does not have would be refused by sbatch. Returns a note
// for the user, empty when no job asks.
std::string gpu_jobs(Round& r, const std::string& mode, bool dry_run) {
  int asking = 0;
  for (const auto& j : r.jobs) asking += j.resources.gpus > 0;
  if (asking == 0) return {};
  const std::string n = std::to_string(asking) + (asking == 1 ? " job asks" : " jobs ask");
  bool keep = mode == "yes";
  std::string why = mode == "yes" ? "--gpus yes" : "--gpus no";
  if (mode == "auto") {
    if (dry_run) return n + " for a GPU (--gpus auto: kept if the cluster has one, by sinfo at submit)";
    try {
      keep = slurm::has_gpus();
    } catch (const std::exception& e) {
      throw CliError(kCluster, std::string(e.what()) + ": cannot tell whether the cluster has GPUs for " + n +
                                   " for one; --gpus yes or --gpus no skips the check");
    }
    why = keep ? "the cluster has GPUs (sinfo)" : "the cluster has no GPU (sinfo lists no gpu GRES)";
  }
  if (!keep)
    for (auto& j : r.jobs) j.resources.gpus = 0;
  return n + " for a GPU: " + why + (keep ? ", so they get one" : ", so they render on the CPU (EGL)");
}

void print_dry_run(const json& sub, const Round& r, const std::string& graph_id, const std::string& gpus) {
  std::cout << "# ibrflow submit --dry-run: " << r.jobs.size() << " jobs; already cached: " << json(r.cached).dump()
            << "\n";
  if (!gpus.empty()) std::cout << "# " << gpus << "\n";
  if (!r.deferred.empty())
    std::cout << "# planned when their inputs are computed (by job " << r.jobs.back().name
              << "): " << json(r.deferred).dump() << "\n";
  for (const slurm::Job& j : r.jobs) {
    std::vector<std::string> after;
    for (const auto& a : j.after) after.push_back(a.rfind("id:", 0) == 0 ? a.substr(3) : "<" + a + ">");
    std::vector<std::string> cmd = slurm::sbatch_args(after);
    cmd.push_back((fs::path(sub.at("dir").get<std::string>()) / "jobs" / (j.name + ".sh")).string());
    std::cout << "\n# job " << j.name << ":";
    for (const auto& c : cmd) std::cout << " " << c;
    std::cout << "\n" << slurm::script(j, graph_id, fs::path(sub.at("dir").get<std::string>()) / "logs");
  }
}

}  // namespace

int cmd_submit(const Registry& reg, const SubmitOptions& o) {
  json sub;
  fs::path dir;
  if (o.resume) {
    dir = fs::absolute(o.dir);
    sub = load_submission(dir);
  } else {
    if (o.engine != "slurm") throw CliError(kUsage, "--engine '" + o.engine + "': the engines are: slurm");
    const std::unique_ptr<Cache> c = open_cache(o.cache);
    const Graph g0 = load_for_run(reg, o.graph, o.sets, o.targets);
    dir = o.dir.empty() ? c->root() / "submissions" / (g0.id + "-" + now_stamp()) : fs::absolute(o.dir);
    std::vector<std::string> plugins;
    for (const auto& p : o.plugin_dirs) plugins.push_back(fs::absolute(p).string());
    sub = {{"ibrflow_submission", 1},
           {"engine", o.engine},
           {"graph", fs::absolute(o.graph).string()},
           {"sets", o.sets},
           {"targets", o.targets},
           {"cache", c->root().string()},
           {"chunk_size", o.chunk_size},
           {"partition", o.partition},
           {"gpus", o.gpus},
           {"plugin_dirs", plugins},
           {"ibrflow", self_exe().string()},
           {"dir", dir.string()},
           {"nodes", json::object()},
           {"rounds", json::array()}};
  }
  const std::unique_ptr<Cache> cache = open_cache(sub.at("cache").get<std::string>());
  const Graph g = graph_of(reg, sub);
  Round r;
  try {
    r = plan_round(reg, *cache, g, sub, static_cast<int>(sub.at("rounds").size()));
  } catch (const GraphInvalid& e) {
    throw CliError(kUsage, sub.at("graph").get<std::string>() + ": " + e.what());
  }
  const std::string gpus = gpu_jobs(r, sub.value("gpus", "auto"), o.dry_run);
  if (o.dry_run) {
    print_dry_run(sub, r, g.id, gpus);
    return kOk;
  }
  if (!o.resume) {
    prepare_out_dir(dir, "submission");
    if (fs::exists(dir / kSubmissionFile))
      throw CliError(kUsage, "submission folder '" + dir.string() + "' already holds a submission");
  }
  if (!gpus.empty()) std::cerr << "ibrflow: " << gpus << "\n";
  submit_round(dir, sub, r, g.id);
  if (o.json) std::cout << json{{"dir", dir.string()}, {"jobs", sub["rounds"].back()["jobs"]}}.dump(2) << "\n";
  std::cerr << "ibrflow: submission " << dir.string() << ": " << r.jobs.size() << " jobs, " << r.cached.size()
            << " nodes cached" << (r.deferred.empty() ? "" : ", " + std::to_string(r.deferred.size()) + " to follow")
            << "; ibrflow status " << dir.string() << "\n";
  return kOk;
}

int cmd_status(const Registry& reg, const SubmissionOptions& o) {
  const fs::path dir = fs::absolute(o.dir);
  const json sub = load_submission(dir);
  std::vector<std::string> ids;
  for (const auto& round : sub.at("rounds"))
    for (const auto& j : round.at("jobs")) ids.push_back(j.at("id").get<std::string>());
  std::map<std::string, std::string> st;
  try {
    st = slurm::states(ids);
  } catch (const std::exception& e) {
    throw CliError(kCluster, e.what());
  }
  const std::unique_ptr<Cache> cache = open_cache(sub.at("cache").get<std::string>());
  const Graph g = graph_of(reg, sub);
  std::vector<std::string> targets;
  for (const auto& t : sub.at("targets")) targets.push_back(t.get<std::string>());
  const JobGraph jg = job_graph(reg, g, targets);
  json nodes = json::object();
  bool complete = true;
  for (const auto& id : jg.order) {
    const bool hit = cache->lookup(jg.types.at(id)->id, jg.keys.at(id)).has_value();
    nodes[id] = hit ? "cached" : "missing";
    complete = complete && hit;
  }
  // Nodes no job makes yet: the last round's continuation job plans them.
  json waiting = json::object();
  if (const json& last = sub.at("rounds").back(); !last.at("deferred").empty() && !last.at("jobs").empty()) {
    const json& c = last.at("jobs").back();
    for (const auto& d : last.at("deferred"))
      if (nodes.value(d.get<std::string>(), "") != "cached")
        waiting[d.get<std::string>()] =
            c.at("name").get<std::string>() + " (job " + c.at("id").get<std::string>() + ")";
  }
  json jobs = json::array();
  bool failed = false;
  for (const auto& round : sub.at("rounds"))
    for (const auto& j : round.at("jobs")) {
      const std::string id = j.at("id").get<std::string>();
      const std::string s = st.count(id) ? st.at(id) : "FINISHED (no longer known to SLURM)";
      failed = failed || s.find("FAIL") != std::string::npos || s.find("CANCEL") != std::string::npos ||
               s.find("TIMEOUT") != std::string::npos || s.find("OUT_OF_ME") != std::string::npos;
      jobs.push_back({{"name", j.at("name")}, {"id", id}, {"state", s}});
    }
  const std::string summary = complete ? "complete" : failed ? "failed" : "running";
  if (o.json) {
    std::cout << json{{"dir", dir.string()}, {"state", summary}, {"nodes", nodes}, {"waiting", waiting}, {"jobs", jobs}}
                     .dump(2)
              << "\n";
  } else {
    for (const auto& j : jobs)
      std::cout << j["name"].get<std::string>() << "\t" << j["id"].get<std::string>() << "\t"
                << j["state"].get<std::string>() << "\n";
    for (const auto& [n, v] : nodes.items())
      std::cout << "node " << n << "\t" << v.get<std::string>()
                << (waiting.contains(n) ? ", planned by " + waiting[n].get<std::string>() + " once its inputs exist"
                                        : "")
                << "\n";
    std::cout << "submission " << dir.string() << ": " << summary << "\n";
  }
  return kOk;
}

int cmd_cancel(const SubmissionOptions& o) {
  const fs::path dir = fs::absolute(o.dir);
  const json sub = load_submission(dir);
  std::vector<std::string> ids;
  for (const auto& round : sub.at("rounds"))
    for (const auto& j : round.at("jobs")) ids.push_back(j.at("id").get<std::string>());
  try {
    slurm::cancel(ids);
  } catch (const std::exception& e) {
    throw CliError(kCluster, e.what());
  }
  std::cerr << "ibrflow: cancelled " << ids.size() << " jobs of " << dir.string() << "\n";
  return kOk;
}

}  // namespace ibrflow::cli
